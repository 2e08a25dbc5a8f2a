#include "seamesh/report/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include "seamesh/core/atomic_file.h"
#include "seamesh/core/error.h"
#include "seamesh/core/stats.h"
#include "seamesh/eval/ate.h"
#include "seamesh/report/base64.h"
#include "seamesh/report/svg_chart.h"

namespace seamesh {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const char* const kEstColor = "#e8890c";
const char* const kGtColor = "#1b9e5a";
const char* const kOnlineColor = "#7b5ea7";
const char* const kLoopColor = "#d62728";

std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

std::string thousands(uint64_t v) {
  std::string s = std::to_string(v), out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (i > 0 && (s.size() - i) % 3 == 0) out += ',';
    out += s[i];
  }
  return out;
}

std::string opt_count(const std::optional<uint64_t>& v) { return v ? thousands(*v) : "n/a"; }

std::string opt_bytes(const std::optional<uint64_t>& v) {
  if (!v) return "n/a";
  const double b = static_cast<double>(*v);
  std::string human = b >= 1 << 20 ? fixed(b / (1 << 20), 2) + " MiB" : b >= 1 << 10 ? fixed(b / 1024, 1) + " KiB" : "";
  return thousands(*v) + (human.empty() ? "" : " (" + human + ")");
}

// No values is NaN here (shown as n/a), not stats.h's 0.
double median_or_nan(const std::vector<double>& v) { return v.empty() ? kNaN : median(v); }

double mean(const std::vector<double>& v) {
  if (v.empty()) return kNaN;
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

std::string missing(const std::string& why) { return "<p class=\"missing\">" + escape_xml(why) + "</p>\n"; }

std::string read_png(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("report: cannot read preview " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string bytes = ss.str();
  static const std::string kSignature = "\x89PNG\r\n\x1a\n";
  if (bytes.compare(0, kSignature.size(), kSignature) != 0) throw IoError("report: preview is not a PNG file: " + path);
  return bytes;
}

std::string section_timing(const ReportData& d) {
  std::string s = "<section id=\"timing\">\n<h2>Processing time per frame</h2>\n";
  if (d.timings.empty()) return s + missing("No per-frame timings were recorded.") + "</section>\n";
  ChartSeries enh{"enhance", "#4e79a7", {}, {}}, trk{"tracking", "#f28e2b", {}, {}}, map{"mapping", "#59a14f", {}, {}};
  std::vector<double> e, t, m, total;
  for (const auto& f : d.timings) {
    for (ChartSeries* c : {&enh, &trk, &map}) c->x.push_back(f.frame);
    enh.y.push_back(f.enhance_ms);
    trk.y.push_back(f.track_ms);
    map.y.push_back(f.map_ms);
    e.push_back(f.enhance_ms);
    t.push_back(f.track_ms);
    m.push_back(f.map_ms);
    total.push_back(f.enhance_ms + f.track_ms + f.map_ms);
  }
  ChartOptions o;
  o.title = "Per-frame processing time, stacked by stage (cf. paper Fig. 9)";
  o.x_label = "frame";
  o.y_label = "time [ms]";
  o.width_px = 900;
  o.height_px = 300;
  // A stage that took no time in any frame (no enhancement) is neither drawn nor listed.
  auto ran = [](const std::vector<double>& v) { return std::any_of(v.begin(), v.end(), [](double x) { return x > 0; }); };
  std::vector<ChartSeries> layers;
  for (const ChartSeries* c : {&enh, &trk, &map})
    if (ran(c->y)) layers.push_back(*c);
  if (layers.empty()) layers.push_back(trk);
  s += stacked_area_svg(o, layers);
  s += "<table class=\"num\"><thead><tr><th>stage</th><th>mean [ms]</th><th>median [ms]</th><th>max [ms]</th></tr>"
       "</thead><tbody>\n";
  const std::pair<const char*, std::vector<double>*> rows[] = {
      {"enhance", &e}, {"tracking", &t}, {"mapping", &m}, {"total", &total}};
  for (const auto& [name, v] : rows) {
    if (v == &e && !ran(e)) continue;
    s += std::string("<tr><td>") + name + "</td><td>" + fixed(mean(*v), 2) + "</td><td>" + fixed(median_or_nan(*v), 2) +
         "</td><td>" + fixed(*std::max_element(v->begin(), v->end()), 2) + "</td></tr>\n";
  }
  s += "</tbody></table>\n<p class=\"note\">" + std::to_string(d.timings.size()) + " frames; median total " +
       fixed(median_or_nan(total), 2) + " ms is " + fixed(1000.0 / std::max(median_or_nan(total), 1e-9), 1) +
       " frames per second.</p>\n";
  // Memory over the run: what a long dive needs (a run without the column shows none).
  ChartSeries rss{"resident set", "#e15759", {}, {}};
  for (const auto& f : d.timings)
    if (f.rss_mb > 0) {
      rss.x.push_back(f.frame);
      rss.y.push_back(f.rss_mb);
    }
  if (!rss.y.empty()) {
    ChartOptions ro = o;
    ro.title = "Memory: the process's resident set after each frame";
    ro.y_label = "RSS [MB]";
    ro.height_px = 220;
    s += line_chart_svg(ro, {rss});
    s += "<p class=\"note\">Resident set: " + fixed(rss.y.front(), 0) + " MB after the first frame, " +
         fixed(*std::max_element(rss.y.begin(), rss.y.end()), 0) + " MB at most, " + fixed(rss.y.back(), 0) +
         " MB after the last.</p>\n";
  }
  s += "</section>\n";
  return s;
}

// Time axis, x/y/z and unwrapped roll/pitch/yaw of a trajectory.
struct TrajectorySeries {
  std::vector<double> t, x, y, z, roll, pitch, yaw;
};

TrajectorySeries trajectory_series(const Trajectory& traj, double t0) {
  TrajectorySeries s;
  Eigen::Vector3d prev(kNaN, kNaN, kNaN);
  for (const auto& p : traj) {
    s.t.push_back(p.stamp_s - t0);
    const Eigen::Vector3d tr = p.T_world_cam.translation();
    s.x.push_back(tr.x());
    s.y.push_back(tr.y());
    s.z.push_back(tr.z());
    Eigen::Vector3d rpy = roll_pitch_yaw_deg(p.T_world_cam.linear());
    // Unwrap, so that a turn through +-180 degrees is a continuous curve.
    if (std::isfinite(prev.x()))
      for (int k = 0; k < 3; ++k) rpy[k] += 360.0 * std::round((prev[k] - rpy[k]) / 360.0);
    prev = rpy;
    s.roll.push_back(rpy[0]);
    s.pitch.push_back(rpy[1]);
    s.yaw.push_back(rpy[2]);
  }
  return s;
}

std::string section_trajectory(const ReportData& d, const Trajectory& ground_truth) {
  std::string s = "<section id=\"trajectory\">\n<h2>Trajectory</h2>\n";
  if (d.estimate.empty() && ground_truth.empty())
    return s + missing("No trajectory was recorded.") + "</section>\n";
  const bool has_gt = !ground_truth.empty();
  if (!has_gt) s += missing("No ground truth for this run: only the estimate is shown.");
  const double t0 = !d.estimate.empty() ? d.estimate.front().stamp_s : ground_truth.front().stamp_s;
  const TrajectorySeries est = trajectory_series(d.estimate, t0), gt = trajectory_series(ground_truth, t0);
  auto pair_chart = [&](const std::string& title, const std::string& ylabel, const std::vector<double>& e,
                        const std::vector<double>& g, double min_span) {
    std::vector<ChartSeries> series;
    if (!d.estimate.empty()) series.push_back({"estimate", kEstColor, est.t, e});
    if (has_gt) series.push_back({"ground truth", kGtColor, gt.t, g, true});
    ChartOptions o;
    o.title = title;
    o.x_label = "time [s]";
    o.y_label = ylabel;
    o.width_px = 440;
    o.height_px = 200;
    o.min_y_span = min_span;
    return chart_worth_drawing(series) ? line_chart_svg(o, series) : std::string();
  };
  // Top view: looking down the world y axis (y points down), x to the right, z (forward) up the page.
  {
    std::vector<ChartSeries> series;
    if (!d.estimate.empty()) series.push_back({"estimate", kEstColor, est.x, est.z});
    if (has_gt) series.push_back({"ground truth", kGtColor, gt.x, gt.z, true});
    ChartOptions o;
    o.title = "Top view (cf. paper Fig. 12)";
    o.x_label = "x [m]";
    o.y_label = "z [m]";
    o.width_px = 520;
    o.height_px = 420;
    o.equal_aspect = true;
    s += "<div class=\"row\">" + line_chart_svg(o, series) + "</div>\n";
  }
  s += "<div class=\"grid\">\n";
  // At least 2 cm and 1 degree of range: below that the curves would only show noise.
  s += pair_chart("x", "x [m]", est.x, gt.x, 0.02) + pair_chart("roll", "roll [deg]", est.roll, gt.roll, 1.0);
  s += pair_chart("y", "y [m]", est.y, gt.y, 0.02) + pair_chart("pitch", "pitch [deg]", est.pitch, gt.pitch, 1.0);
  s += pair_chart("z", "z [m]", est.z, gt.z, 0.02) + pair_chart("yaw", "yaw [deg]", est.yaw, gt.yaw, 1.0);
  s += "</div>\n<p class=\"note\">World frame of the first camera: x right, y down, z forward. Roll is about the "
       "optical axis, pitch about the camera's x axis, yaw about its y axis.</p>\n</section>\n";
  return s;
}

std::string section_features(const ReportData& d) {
  std::string s = "<section id=\"features\">\n<h2>Features with and without enhancement</h2>\n";
  const FeatureCounts& f = d.features;
  if (f.empty()) return s + missing("Feature counts were not recorded for this run.") + "</section>\n";
  std::vector<double> x(f.frame.begin(), f.frame.end());
  auto check = [&](const std::vector<double>& v, const char* name) {
    if (!v.empty() && v.size() != x.size())
      throw Error(std::string("report: feature series ") + name + " has " + std::to_string(v.size()) +
                  " values for " + std::to_string(x.size()) + " frames");
  };
  check(f.gftt_raw, "gftt_raw");
  check(f.gftt_enhanced, "gftt_enhanced");
  check(f.orb_raw, "orb_raw");
  check(f.orb_enhanced, "orb_enhanced");
  auto series_of = [&](const std::vector<double>& raw, const std::vector<double>& enh) {
    std::vector<ChartSeries> series;
    if (!raw.empty()) series.push_back({"without enhancement", "#7f7f7f", x, raw, true});
    if (!enh.empty()) series.push_back({"with enhancement", "#1f77b4", x, enh});
    return series;
  };
  const bool gftt = chart_worth_drawing(series_of(f.gftt_raw, f.gftt_enhanced)),
             orb = chart_worth_drawing(series_of(f.orb_raw, f.orb_enhanced));
  // Identical counts with and without (nothing enhanced) compare nothing: no section.
  if (!gftt && !orb) return "";
  auto chart = [&](const std::string& title, const std::vector<double>& raw, const std::vector<double>& enh) {
    const std::vector<ChartSeries> series = series_of(raw, enh);
    ChartOptions o;
    o.title = title;
    o.x_label = "frame";
    o.y_label = "features";
    o.y_from_zero = true;
    o.width_px = 440;
    return line_chart_svg(o, series);
  };
  s += "<div class=\"grid\">\n";
  if (gftt) s += chart("GFTT corners (cf. paper Fig. 7)", f.gftt_raw, f.gftt_enhanced);
  if (orb) s += chart("ORB features", f.orb_raw, f.orb_enhanced);
  s += "</div>\n<table class=\"num\"><thead><tr><th>detector</th><th>median without</th><th>median with</th></tr>"
       "</thead><tbody>\n";
  s += "<tr><td>GFTT</td><td>" + fixed(median_or_nan(f.gftt_raw), 0) + "</td><td>" +
       fixed(median_or_nan(f.gftt_enhanced), 0) + "</td></tr>\n<tr><td>ORB</td><td>" +
       fixed(median_or_nan(f.orb_raw), 0) + "</td><td>" + fixed(median_or_nan(f.orb_enhanced), 0) +
       "</td></tr>\n</tbody></table>\n</section>\n";
  return s;
}

std::string section_map_size(const ReportData& d) {
  std::string s = "<section id=\"map-size\">\n<h2>Map size</h2>\n";
  if (!d.map_size) return s + missing("Map size was not recorded.") + "</section>\n";
  const MapSizeTable& m = *d.map_size;
  s += "<table class=\"num\"><caption>Mesh against point cloud and 1&nbsp;cm voxels (cf. paper Table II)</caption>"
       "<thead><tr><th></th><th>Mesh</th><th>Point cloud</th><th>Voxel (1 cm)</th></tr></thead><tbody>\n";
  s += "<tr><td>points / vertices / voxels</td><td>" + opt_count(m.mesh_vertices) + "</td><td>" +
       opt_count(m.point_cloud_points) + "</td><td>" + (m.voxels_estimated ? "&asymp;&nbsp;" : "") +
       opt_count(m.voxels_1cm) + "</td></tr>\n";
  s += "<tr><td>triangles</td><td>" + opt_count(m.mesh_triangles) + "</td><td>&ndash;</td><td>&ndash;</td></tr>\n";
  s += "<tr><td>bytes</td><td>" + opt_bytes(m.mesh_bytes) + "</td><td>" + opt_bytes(m.point_cloud_bytes) + "</td><td>" +
       opt_bytes(m.voxel_bytes) + "</td></tr>\n</tbody></table>\n";
  if (m.voxels_estimated)
    s += "<p class=\"note\">&asymp; The voxel count is estimated (HyperLogLog, standard error about 0.4&nbsp;%): past "
         "a million voxels the run does not hold a voxel map to count it.</p>\n";
  s += "</section>\n";
  return s;
}

// ATE (SE(3)-aligned, as the run's own) of `est` against the aligned ground
// truth; nullopt when too few poses match in time.
std::optional<ErrorStats> ate_against(const Trajectory& est, const Trajectory& gt) {
  if (est.size() < 3 || gt.size() < 3) return std::nullopt;
  try {
    return compute_ate(est, gt, AteOptions{}).stats;
  } catch (const Error&) {
    return std::nullopt;
  }
}

// The online trajectory's ATE, when the report has ground truth and an online trajectory.
std::optional<ErrorStats> online_ate(const ReportData& d) {
  if (!d.loop_closing || d.ground_truth.empty()) return std::nullopt;
  return ate_against(d.loop_closing->online, d.ground_truth);
}

// The two world axes along which the trajectories extend most, in index
// order: a top view of a survey whatever way its first camera looked.
std::pair<int, int> largest_extent_axes(const std::vector<const Trajectory*>& trajs) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (const Trajectory* t : trajs)
    for (const auto& p : *t) {
      lo = lo.cwiseMin(p.T_world_cam.translation());
      hi = hi.cwiseMax(p.T_world_cam.translation());
    }
  if (!(hi.x() >= lo.x())) return {0, 2};  // nothing: the usual x/z top view
  const Eigen::Vector3d ext = hi - lo;
  int drop = 1;  // the axis of least extent; a tie keeps y (down, the usual top view) dropped
  for (int k : {0, 2})
    if (ext[k] < ext[drop]) drop = k;
  const int a = drop == 0 ? 1 : 0, b = drop == 2 ? 1 : 2;
  return {a, b};
}

std::string section_loop_closure(const ReportData& d) {
  if (!d.loop_closing) return "";
  const LoopClosingData& lc = *d.loop_closing;
  std::string s = "<section id=\"loop-closure\">\n<h2>Loop closure</h2>\n";
  if (!lc.enabled)
    s += missing("Loop closing off (Tracking.loop_closing = false): no loop closed.");
  else if (lc.closures.empty())
    s += missing("Loop closing on: no loop closed.");
  else
    s += "<p>" + std::to_string(lc.loops) + (lc.loops == 1 ? " loop" : " loops") + " closed, " +
         std::to_string(lc.merges) + (lc.merges == 1 ? " map merge" : " map merges") + ".</p>\n";

  const bool has_online = !lc.online.empty();
  const bool has_gt = !d.ground_truth.empty();
  if (has_online || !lc.closures.empty()) {
    const std::pair<int, int> axes = largest_extent_axes({&lc.online, &d.estimate, &d.ground_truth});
    const int a = axes.first, b = axes.second;
    static const char* const kAxis[3] = {"x", "y", "z"};
    auto series = [&](const Trajectory& t, const std::string& name, const char* color, bool dashed) {
      ChartSeries c{name, color, {}, {}, dashed};
      for (const auto& p : t) {
        c.x.push_back(p.T_world_cam.translation()[a]);
        c.y.push_back(p.T_world_cam.translation()[b]);
      }
      return c;
    };
    std::vector<ChartSeries> plot;
    if (has_online) plot.push_back(series(lc.online, "online (as tracked)", kOnlineColor, true));
    if (!d.estimate.empty()) plot.push_back(series(d.estimate, "final (corrected)", kEstColor, false));
    if (has_gt) plot.push_back(series(d.ground_truth, "ground truth", kGtColor, true));
    // One segment per closure from the query to the matched keyframe; NaN breaks the line between them.
    ChartSeries edges{"loop edges", kLoopColor, {}, {}};
    for (const auto& c : lc.closures) {
      if (!c.query_position || !c.match_position) continue;
      for (const Eigen::Vector3d* p : {&*c.query_position, &*c.match_position}) {
        edges.x.push_back((*p)[a]);
        edges.y.push_back((*p)[b]);
      }
      edges.x.push_back(kNaN);
      edges.y.push_back(kNaN);
    }
    if (!edges.x.empty()) plot.push_back(edges);
    ChartOptions o;
    o.title = "Top view: the trajectory as tracked and after loop correction";
    o.x_label = std::string(kAxis[a]) + " [m]";
    o.y_label = std::string(kAxis[b]) + " [m]";
    o.width_px = 620;
    o.height_px = 480;
    o.equal_aspect = true;
    s += "<div class=\"row\">" + line_chart_svg(o, plot) + "</div>\n";
  }
  if (!has_online) s += missing("No trajectory_online.tum: the trajectory as tracked was not recorded.");

  if (has_gt && has_online) {
    const auto fin = ate_against(d.estimate, d.ground_truth), onl = ate_against(lc.online, d.ground_truth);
    s += "<table class=\"num\"><caption>ATE against ground truth, SE(3)-aligned [m]</caption><thead><tr><th></th>"
         "<th>RMSE</th><th>Mean</th><th>Max</th></tr></thead><tbody>\n";
    auto row = [](const char* name, const std::optional<ErrorStats>& st) {
      return std::string("<tr><td>") + name + "</td><td>" + (st ? fixed(st->rmse, 6) : "n/a") + "</td><td>" +
             (st ? fixed(st->mean, 6) : "n/a") + "</td><td>" + (st ? fixed(st->max, 6) : "n/a") + "</td></tr>\n";
    };
    s += row("final (corrected)", fin) + row("online (as tracked)", onl);
    s += "</tbody></table>\n";
  }

  if (!lc.closures.empty()) {
    auto num = [](int v) { return v >= 0 ? std::to_string(v) : std::string("n/a"); };
    // With ground truth: how far apart the two frames of a closure really were
    // (a large distance flags a false loop).
    auto gt_center = [&](int frame) -> std::optional<Eigen::Vector3d> {
      const auto it = std::find_if(d.timings.begin(), d.timings.end(),
                                   [&](const FrameTiming& t) { return t.frame == frame; });
      if (frame < 0 || it == d.timings.end()) return std::nullopt;
      const auto near = std::min_element(
          d.ground_truth.begin(), d.ground_truth.end(), [&](const StampedPose& a, const StampedPose& b) {
            return std::abs(a.stamp_s - it->stamp_s) < std::abs(b.stamp_s - it->stamp_s);
          });
      if (near == d.ground_truth.end() || std::abs(near->stamp_s - it->stamp_s) > 0.05) return std::nullopt;
      return Eigen::Vector3d(near->T_world_cam.translation());
    };
    s += "<table class=\"num\" id=\"closures\"><caption>Closures</caption><thead><tr><th>kind</th><th>frame</th>"
         "<th>keyframe</th><th>matched frame</th><th>matched keyframe</th><th>inliers</th><th>correction [m]</th>"
         "<th>correction [deg]</th><th>time [ms]</th><th>global BA [ms]</th>" +
         std::string(has_gt ? "<th>ground-truth distance [m]</th>" : "") + "</tr></thead><tbody>\n";
    for (const auto& c : lc.closures) {
      s += "<tr><td>" + escape_xml(c.kind) + "</td><td>" + num(c.frame) + "</td><td>" + num(c.keyframe) +
           "</td><td>" + num(c.matched_frame) + "</td><td>" + num(c.matched_keyframe) + "</td><td>" +
           num(c.inliers) + "</td><td>" + fixed(c.correction_m, 3) + "</td><td>" + fixed(c.correction_deg, 2) +
           "</td><td>" + fixed(c.time_ms, 1) + "</td><td>" + fixed(c.global_ba_ms, 1) + "</td>";
      if (has_gt) {
        const auto q = gt_center(c.frame), m = gt_center(c.matched_frame);
        s += "<td>" + (q && m ? fixed((*q - *m).norm(), 3) : std::string("n/a")) + "</td>";
      }
      s += "</tr>\n";
    }
    s += "</tbody></table>\n";
  }
  s += "</section>\n";
  return s;
}

// The per-pose error over time and the top view coloured by it (evo_ape --plot).
std::string ate_plots(const ReportData& d, const Trajectory& ground_truth) {
  const std::optional<PoseErrors> pe = pose_errors(d.estimate, ground_truth);
  if (!pe) return "";
  std::string s = "<div class=\"grid\">\n";
  {
    ChartOptions o;
    o.title = "ATE over time (translation, SE(3)-aligned)";
    o.x_label = "time [s]";
    o.y_label = "ATE [m]";
    o.width_px = 440;
    o.height_px = 260;
    o.y_from_zero = true;
    std::vector<ChartSeries> series{{"translational error", kEstColor, pe->t_s, pe->error_m}};
    s += line_chart_svg(o, series);
  }
  {
    ColoredSeries c;
    c.name = "estimate";
    c.value = pe->error_m;
    c.value_label = "ATE [m]";
    for (const auto& p : pe->position) {
      c.x.push_back(p.x());
      c.y.push_back(p.z());
    }
    ChartSeries gt{"ground truth", "#9aa3ab", {}, {}, true};
    for (const auto& p : ground_truth) {
      gt.x.push_back(p.T_world_cam.translation().x());
      gt.y.push_back(p.T_world_cam.translation().z());
    }
    ChartOptions o;
    o.title = "Top view coloured by ATE";
    o.x_label = "x [m]";
    o.y_label = "z [m]";
    o.width_px = 440;
    o.height_px = 360;
    o.equal_aspect = true;
    s += colored_line_chart_svg(o, {gt}, c);
  }
  s += "</div>\n";
  return s;
}

std::string section_rpe(const ReportData& d) {
  if (d.rpe.empty()) return "";
  std::string s = "<section id=\"rpe\">\n<h2>Relative pose error</h2>\n";
  s += "<table class=\"num\"><caption>RPE over pose pairs delta apart (evo_rpe, no alignment)</caption><thead><tr>"
       "<th>delta</th><th>trans. RMSE [m]</th><th>trans. mean [m]</th><th>trans. median [m]</th><th>trans. max [m]</th>"
       "<th>rot. RMSE [deg]</th><th>rot. mean [deg]</th><th>rot. median [deg]</th><th>rot. max [deg]</th>"
       "<th>pairs</th></tr></thead><tbody>\n";
  for (const auto& r : d.rpe)
    s += "<tr><td>" + escape_xml(r.delta) + "</td><td>" + fixed(r.trans_rmse_m, 6) + "</td><td>" +
         fixed(r.trans_mean_m, 6) + "</td><td>" + fixed(r.trans_median_m, 6) + "</td><td>" + fixed(r.trans_max_m, 6) +
         "</td><td>" + fixed(r.rot_rmse_deg, 4) + "</td><td>" + fixed(r.rot_mean_deg, 4) + "</td><td>" +
         fixed(r.rot_median_deg, 4) + "</td><td>" + fixed(r.rot_max_deg, 4) + "</td><td>" + std::to_string(r.pairs) +
         "</td></tr>\n";
  s += "</tbody></table>\n<p class=\"note\">1 frame: consecutive matched poses (drift per frame). 1 s: every pose "
       "against the one a second later (the TUM benchmark's delta), drift per second.</p>\n</section>\n";
  return s;
}

std::string section_ate(const ReportData& d, const Trajectory& ground_truth) {
  std::string s = "<section id=\"ate\">\n<h2>Absolute trajectory error</h2>\n";
  if (d.ate.empty())
    return s + missing("No ATE: the sequence has no ground truth, or it was not evaluated.") + "</section>\n";
  s += "<table class=\"num\"><caption>ATE [m] (cf. paper Table III)</caption><thead><tr><th></th><th>Mean</th>"
       "<th>Median</th><th>RMSE</th><th>Std</th><th>Max</th><th>poses</th></tr></thead><tbody>\n";
  for (const auto& r : d.ate)
    s += "<tr><td>" + escape_xml(r.name) + "</td><td>" + fixed(r.mean_m, 6) + "</td><td>" + fixed(r.median_m, 6) +
         "</td><td>" + fixed(r.rmse_m, 6) + "</td><td>" + fixed(r.std_m, 6) + "</td><td>" + fixed(r.max_m, 6) +
         "</td><td>" + std::to_string(r.matched) + "</td></tr>\n";
  // Next to the final figure, the trajectory as it was tracked (before loop corrections).
  if (const auto onl = online_ate(d))
    s += "<tr><td>online (as tracked, before loop corrections)</td><td>" + fixed(onl->mean, 6) + "</td><td>" +
         fixed(onl->median, 6) + "</td><td>" + fixed(onl->rmse, 6) + "</td><td>" + fixed(onl->std, 6) + "</td><td>" +
         fixed(onl->max, 6) + "</td><td>" + std::to_string(onl->count) + "</td></tr>\n";
  s += "</tbody></table>\n";
  s += ate_plots(d, ground_truth);
  s += "</section>\n";
  return s;
}

std::string section_previews(const ReportData& d) {
  std::string s = "<section id=\"previews\">\n<h2>Preview renders</h2>\n";
  if (d.preview_pngs.empty()) return s + missing("No preview renders.") + "</section>\n";
  s += "<div class=\"previews\">\n";
  for (size_t k = 0; k < d.preview_pngs.size(); ++k) {
    const std::string& path = d.preview_pngs[k];
    const std::string name = path.substr(path.find_last_of('/') + 1);
    const std::string caption =
        k < d.preview_captions.size() && !d.preview_captions[k].empty() ? d.preview_captions[k] : name;
    s += "<figure><img alt=\"" + escape_xml(name) + "\" src=\"data:image/png;base64," + base64_encode(read_png(path)) +
         "\"><figcaption>" + escape_xml(caption) + "</figcaption></figure>\n";
  }
  s += "</div>\n</section>\n";
  return s;
}

const char* const kStyle = R"(
body { font: 14px/1.45 system-ui, -apple-system, "Segoe UI", sans-serif; margin: 0 auto; max-width: 960px;
  padding: 16px 20px 40px; color: #1c2630; background: #fff; }
h1 { margin-bottom: 2px; } h2 { border-bottom: 1px solid #d5dbe1; padding-bottom: 3px; margin-top: 32px; }
.sub { color: #5a6b7b; margin-top: 0; }
dl.facts { display: grid; grid-template-columns: max-content 1fr; gap: 2px 16px; }
dl.facts dt { color: #5a6b7b; } dl.facts dd { margin: 0; }
table { border-collapse: collapse; margin: 10px 0; }
th, td { border: 1px solid #d5dbe1; padding: 3px 10px; }
table.num td:not(:first-child) { text-align: right; font-variant-numeric: tabular-nums; }
caption { caption-side: top; text-align: left; color: #5a6b7b; padding-bottom: 4px; }
.grid { display: grid; grid-template-columns: repeat(auto-fill, minmax(440px, 1fr)); gap: 6px; }
svg.chart { max-width: 100%; height: auto; }
.missing { color: #8a5a00; background: #fff6e0; padding: 6px 10px; border-radius: 4px; }
.note { color: #5a6b7b; font-size: 12px; }
.previews { display: flex; flex-wrap: wrap; gap: 10px; }
.previews figure { margin: 0; } .previews img { max-width: 460px; border: 1px solid #d5dbe1; }
pre { background: #f4f6f8; padding: 8px; overflow: auto; font-size: 12px; }
)";

}  // namespace

Eigen::Vector3d roll_pitch_yaw_deg(const Eigen::Matrix3d& R) {
  // With R = Ry(yaw) Rx(pitch) Rz(roll): row 1 is [cp sr, cp cr, -sp] and
  // column 2 is [sy cp, -sp, cy cp].
  const double pitch = std::asin(std::clamp(-R(1, 2), -1.0, 1.0));
  const double roll = std::atan2(R(1, 0), R(1, 1));
  const double yaw = std::atan2(R(0, 2), R(2, 2));
  const double k = 180.0 / M_PI;
  return {roll * k, pitch * k, yaw * k};
}

bool chart_worth_drawing(const std::vector<ChartSeries>& series) {
  bool any = false;
  for (const auto& c : series)
    for (size_t i = 0; i < std::min(c.x.size(), c.y.size()) && !any; ++i)
      any = std::isfinite(c.x[i]) && std::isfinite(c.y[i]);
  if (!any) return false;
  if (series.size() < 2) return true;
  for (size_t k = 1; k < series.size(); ++k)
    if (series[k].x != series[0].x || series[k].y != series[0].y) return true;
  return false;
}

Trajectory ground_truth_of_run(const ReportData& d, double max_dt_s) {
  std::vector<double> stamps;
  for (const auto& t : d.timings) stamps.push_back(t.stamp_s);
  if (stamps.empty())
    for (const auto& p : d.estimate) stamps.push_back(p.stamp_s);
  if (stamps.empty()) return d.ground_truth;  // nothing says what the run covered
  return crop_to_span(d.ground_truth, stamps, max_dt_s);
}

std::optional<PoseErrors> pose_errors(const Trajectory& est, const Trajectory& gt) {
  if (est.size() < 3 || gt.size() < 3) return std::nullopt;
  AteResult r;
  try {
    r = compute_ate(est, gt, AteOptions{});
  } catch (const Error&) {
    return std::nullopt;
  }
  std::vector<size_t> order(r.pairs.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return est[r.pairs[a].first].stamp_s < est[r.pairs[b].first].stamp_s; });
  PoseErrors pe;
  const double t0 = std::min_element(est.begin(), est.end(), [](const StampedPose& a, const StampedPose& b) {
                      return a.stamp_s < b.stamp_s;
                    })->stamp_s;
  const Similarity& S = r.alignment;
  for (size_t k : order) {
    const StampedPose& p = est[r.pairs[k].first];
    pe.t_s.push_back(p.stamp_s - t0);
    pe.position.push_back(S.R * (S.s * p.T_world_cam.translation()) + S.t);
    pe.error_m.push_back(r.errors[k]);
  }
  return pe;
}

std::string render_report_html(const ReportData& d) {
  std::string h = "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
                  escape_xml(d.title) + "</title>\n<style>" + kStyle + "</style>\n</head>\n<body>\n";
  h += "<h1>" + escape_xml(d.title) + "</h1>\n";
  if (!d.dataset.empty()) h += "<p class=\"sub\">dataset: " + escape_xml(d.dataset) + "</p>\n";
  if (!d.summary.empty()) {
    h += "<dl class=\"facts\" id=\"summary\">\n";
    for (const auto& [k, v] : d.summary) h += "<dt>" + escape_xml(k) + "</dt><dd>" + escape_xml(v) + "</dd>\n";
    h += "</dl>\n";
  }
  const Trajectory gt = ground_truth_of_run(d);
  // Loop closing's plots and tables see the run's ground truth too.
  ReportData run = d;
  run.ground_truth = gt;
  h += section_timing(d);
  h += section_trajectory(d, gt);
  h += section_features(d);
  h += section_map_size(d);
  h += section_ate(d, gt);
  h += section_rpe(d);
  h += section_loop_closure(run);
  h += section_previews(d);
  h += "<section id=\"settings\">\n<h2>Settings</h2>\n";
  h += d.settings_text.empty() ? missing("No settings recorded.")
                               : "<pre>" + escape_xml(d.settings_text) + "</pre>\n";
  h += "</section>\n</body>\n</html>\n";
  return h;
}

void write_report_html(const std::string& path, const ReportData& data) {
  write_file_atomic(path, render_report_html(data));
}

}  // namespace seamesh
