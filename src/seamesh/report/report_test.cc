#include "seamesh/report/report.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"

namespace seamesh {
namespace {

using testing::count_occurrences;

constexpr double kNaNForTest = std::numeric_limits<double>::quiet_NaN();

// The text of the element with id `id` (up to its closing </section>).
std::string section(const std::string& html, const std::string& id) {
  const size_t b = html.find("<section id=\"" + id + "\">");
  if (b == std::string::npos) return "";
  return html.substr(b, html.find("</section>", b) - b);
}

Trajectory circle(double radius, double phase) {
  Trajectory t;
  for (int i = 0; i < 40; ++i) {
    const double a = i * 0.1 + phase;
    StampedPose p;
    p.stamp_s = 100 + i * 0.1;
    p.T_world_cam = make_pose({radius * std::cos(a), 0.1 * i, radius * std::sin(a)},
                              Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY())));
    t.push_back(p);
  }
  return t;
}

ReportData full_data(const std::string& dir) {
  ReportData d;
  d.title = "Run <1> & \"friends\"";
  d.dataset = "/data/tum_fr1_rpy";
  d.settings_text = "Mapping.lp_px: 8\nWeird: <script>alert(1)</script>";
  d.summary = {{"frames", "40"}, {"keyframes", "7"}};
  for (int i = 0; i < 40; ++i) d.timings.push_back({i, 100 + i * 0.1, 2.0, 18.0 + i % 3, 11.0});
  d.estimate = circle(1.0, 0.0);
  d.ground_truth = circle(1.02, 0.01);
  for (int i = 0; i < 40; ++i) {
    d.features.frame.push_back(i);
    d.features.gftt_raw.push_back(100 + i);
    d.features.gftt_enhanced.push_back(300 + i);
    d.features.orb_raw.push_back(500);
    d.features.orb_enhanced.push_back(900);
  }
  d.map_size = MapSizeTable{17538, 34000, 1234567, 22833823, 365341168, 13997, std::nullopt};
  d.ate = {{"without image enhancement", 0.038324, 0.020187, 0.055224, 0.01, 0.001, 0.2, 40},
           {"with image enhancement", 0.018117, 0.012457, 0.024910, 0.01, 0.001, 0.1, 40}};
  const std::string png = dir + "/preview.png";
  cv::imwrite(png, cv::Mat(8, 8, CV_8UC3, cv::Scalar(10, 200, 30)));
  d.preview_pngs = {png};
  return d;
}

TEST(Report, EverySectionWithItsContent) {
  const std::string dir = testing::make_temp_dir("report");
  const std::string html = render_report_html(full_data(dir));
  EXPECT_EQ(html.rfind("<!doctype html>", 0), 0u);
  for (const char* id : {"timing", "trajectory", "features", "map-size", "ate", "previews", "settings"})
    EXPECT_FALSE(section(html, id).empty()) << id;
  EXPECT_EQ(count_occurrences(html, "<svg"), count_occurrences(html, "</svg>"));
  EXPECT_EQ(count_occurrences(section(html, "timing"), "<svg"), 1);
  EXPECT_EQ(count_occurrences(section(html, "timing"), "<polygon"), 3);  // enhance, tracking, mapping
  // Top view + x, z and yaw: the fixture's estimate has the ground truth's y,
  // roll and pitch exactly, and charts of identical series are left out.
  EXPECT_EQ(count_occurrences(section(html, "trajectory"), "<svg"), 4);
  EXPECT_EQ(count_occurrences(section(html, "features"), "<svg"), 2);   // GFTT and ORB
  EXPECT_EQ(section(html, "missing").size(), 0u);
  EXPECT_EQ(html.find("class=\"missing\""), std::string::npos);
  // No external resources: readable offline.
  EXPECT_EQ(html.find("src=\"http"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
}

TEST(Report, TablesCarryTheValues) {
  const std::string dir = testing::make_temp_dir("report");
  const std::string html = render_report_html(full_data(dir));
  const std::string ate = section(html, "ate");
  for (const char* v : {"0.038324", "0.020187", "0.055224", "0.018117", "0.012457", "0.024910"})
    EXPECT_NE(ate.find(v), std::string::npos) << v;
  EXPECT_NE(ate.find("with image enhancement"), std::string::npos);
  const std::string map = section(html, "map-size");
  for (const char* v : {"17,538", "22,833,823", "13,997", "34,000", "1,234,567"})
    EXPECT_NE(map.find(v), std::string::npos) << v;
  EXPECT_NE(map.find("n/a"), std::string::npos);  // voxel bytes unknown
  const std::string timing = section(html, "timing");
  EXPECT_NE(timing.find("<td>mapping</td><td>11.00</td>"), std::string::npos);
  EXPECT_NE(timing.find("<td>enhance</td><td>2.00</td><td>2.00</td>"), std::string::npos);
  const std::string features = section(html, "features");
  EXPECT_NE(features.find("<td>ORB</td><td>500</td><td>900</td>"), std::string::npos);
}

TEST(Report, EscapesText) {
  const std::string dir = testing::make_temp_dir("report");
  const std::string html = render_report_html(full_data(dir));
  EXPECT_NE(html.find("<title>Run &lt;1&gt; &amp; &quot;friends&quot;</title>"), std::string::npos);
  EXPECT_EQ(html.find("<script>alert"), std::string::npos);
  EXPECT_NE(html.find("&lt;script&gt;alert(1)&lt;/script&gt;"), std::string::npos);
}

TEST(Report, PreviewIsEmbeddedAsBase64) {
  const std::string dir = testing::make_temp_dir("report");
  const std::string html = render_report_html(full_data(dir));
  EXPECT_NE(section(html, "previews").find("src=\"data:image/png;base64,iVBORw0KGgo"), std::string::npos);
}

TEST(Report, MissingOptionalDataIsExplained) {
  ReportData d;
  d.estimate = circle(1.0, 0.0);  // no ground truth, features, map size, ATE, previews, timings
  const std::string html = render_report_html(d);
  for (const char* id : {"timing", "features", "map-size", "ate", "previews", "settings"})
    EXPECT_NE(section(html, id).find("class=\"missing\""), std::string::npos) << id;
  const std::string traj = section(html, "trajectory");
  EXPECT_NE(traj.find("No ground truth"), std::string::npos);
  EXPECT_EQ(count_occurrences(traj, "<svg"), 7);
  EXPECT_EQ(traj.find("ground truth</text>"), std::string::npos);  // no legend entry for it
  EXPECT_EQ(count_occurrences(traj, "<polyline"), 7);
}

TEST(ChartWorthDrawing, EmptyOrIdenticalSeriesCompareNothing) {
  const ChartSeries a{"a", "#000", {0, 1, 2}, {5, 6, 7}}, b{"b", "#111", {0, 1, 2}, {5, 6, 7}},
      c{"c", "#222", {0, 1, 2}, {5, 6, 8}}, empty{"e", "#333", {}, {}},
      nan{"n", "#444", {0, 1}, {kNaNForTest, kNaNForTest}};
  EXPECT_TRUE(chart_worth_drawing({a}));
  EXPECT_TRUE(chart_worth_drawing({a, c}));
  EXPECT_TRUE(chart_worth_drawing({a, b, c}));
  EXPECT_FALSE(chart_worth_drawing({a, b}));  // identical: nothing to compare
  EXPECT_FALSE(chart_worth_drawing({}));
  EXPECT_FALSE(chart_worth_drawing({empty}));
  EXPECT_FALSE(chart_worth_drawing({empty, nan}));
}

TEST(Report, WithoutEnhancementTheComparisonChartsAndTheEnhanceStageAreLeftOut) {
  const std::string dir = testing::make_temp_dir("report");
  ReportData d = full_data(dir);
  // --enhance none: the enhanced image is the raw one, and enhancement takes no time.
  d.features.gftt_enhanced = d.features.gftt_raw;
  d.features.orb_enhanced = d.features.orb_raw;
  for (auto& t : d.timings) t.enhance_ms = 0;
  const std::string html = render_report_html(d);
  EXPECT_EQ(html.find("id=\"features\""), std::string::npos);
  EXPECT_EQ(html.find("Features with and without enhancement"), std::string::npos);  // no empty heading
  EXPECT_EQ(html.find("with enhancement</text>"), std::string::npos);
  const std::string timing = section(html, "timing");
  EXPECT_EQ(count_occurrences(timing, "<polygon"), 2);  // tracking, mapping
  EXPECT_EQ(timing.find("<td>enhance</td>"), std::string::npos);
  EXPECT_NE(timing.find("<td>tracking</td>"), std::string::npos);
  // One detector differing still draws that one chart only.
  d.features.orb_enhanced[3] += 1;
  EXPECT_EQ(count_occurrences(section(render_report_html(d), "features"), "<svg"), 1);
}

TEST(Report, GroundTruthIsCroppedToTheStampsOfTheRun) {
  ReportData d;
  // Ground truth over 0..20 s at 10 Hz; the run processed 5.0..6.0 s.
  for (int i = 0; i <= 200; ++i) {
    StampedPose p;
    p.stamp_s = i * 0.1;
    p.T_world_cam = make_pose({0.01 * i * i, 0.0, 0.1 * i}, Eigen::Quaterniond::Identity());
    d.ground_truth.push_back(p);
  }
  for (int i = 50; i <= 60; ++i) {
    d.timings.push_back({i, i * 0.1, 0, 10, 10});
    d.estimate.push_back(d.ground_truth[i]);
  }
  Trajectory gt = ground_truth_of_run(d);
  ASSERT_EQ(gt.size(), 11u);
  EXPECT_NEAR(gt.front().stamp_s, 5.0, 1e-9);
  EXPECT_NEAR(gt.back().stamp_s, 6.0, 1e-9);
  // The timings, not the estimate, give the span: a lost last frame still counts.
  d.timings.push_back({61, 6.1, 0, 10, 10});
  EXPECT_EQ(ground_truth_of_run(d).size(), 12u);
  // No timings: the estimate's stamps.
  d.timings.clear();
  EXPECT_EQ(ground_truth_of_run(d).size(), 11u);
  // The top view draws only the cropped ground truth: its dashed polyline has 11 points.
  const std::string traj = section(render_report_html(d), "trajectory");
  const size_t dashed = traj.find("stroke-dasharray=\"5 3\" points=\"");
  ASSERT_NE(dashed, std::string::npos);
  const std::string pts = traj.substr(dashed, traj.find("\"/>", dashed) - dashed);
  EXPECT_EQ(count_occurrences(pts, ","), 11);
}

TEST(Report, PoseErrorsFollowTheEstimateInTimeAndPeakWhereItErred) {
  const Trajectory gt = circle(1.0, 0.0);
  Trajectory est = gt;
  est[17].T_world_cam.translation() += Eigen::Vector3d(0.0, 0.4, 0.0);
  std::reverse(est.begin(), est.end());  // order of the file does not matter
  const auto pe = pose_errors(est, gt);
  ASSERT_TRUE(pe.has_value());
  ASSERT_EQ(pe->error_m.size(), gt.size());
  EXPECT_TRUE(std::is_sorted(pe->t_s.begin(), pe->t_s.end()));
  EXPECT_NEAR(pe->t_s.front(), 0.0, 1e-9);
  const size_t worst = std::max_element(pe->error_m.begin(), pe->error_m.end()) - pe->error_m.begin();
  EXPECT_EQ(worst, 17u);
  EXPECT_GT(pe->error_m[17], 0.3);
  EXPECT_FALSE(pose_errors(est, {}).has_value());
}

TEST(Report, AteSectionPlotsTheErrorOverTimeAndColouredTopViewAndRpeTable) {
  const std::string dir = testing::make_temp_dir("report");
  ReportData d = full_data(dir);
  RpeRow r;
  r.delta = "1 frame";
  r.trans_rmse_m = 0.012345;
  r.rot_rmse_deg = 0.5;
  r.pairs = 39;
  d.rpe = {r};
  const std::string html = render_report_html(d);
  const std::string ate = section(html, "ate");
  EXPECT_NE(ate.find("ATE over time"), std::string::npos);
  EXPECT_NE(ate.find("Top view coloured by ATE"), std::string::npos);
  EXPECT_NE(ate.find("class=\"colorbar\""), std::string::npos);
  EXPECT_EQ(count_occurrences(ate, "<svg"), 2);
  const std::string rpe = section(html, "rpe");
  EXPECT_NE(rpe.find("<td>1 frame</td><td>0.012345</td>"), std::string::npos) << rpe;
  EXPECT_NE(rpe.find("<td>0.5000</td>"), std::string::npos);
  EXPECT_NE(rpe.find("<td>39</td>"), std::string::npos);
  d.rpe.clear();
  EXPECT_EQ(render_report_html(d).find("id=\"rpe\""), std::string::npos);
  // Without ground truth there is nothing to plot the error of.
  d.ground_truth.clear();
  EXPECT_EQ(count_occurrences(section(render_report_html(d), "ate"), "<svg"), 0);
}

TEST(Report, PreviewCaptionsReplaceTheFileName) {
  const std::string dir = testing::make_temp_dir("report");
  ReportData d = full_data(dir);
  d.preview_captions = {"From above & framed"};
  const std::string p = section(render_report_html(d), "previews");
  EXPECT_NE(p.find("<figcaption>From above &amp; framed</figcaption>"), std::string::npos);
}

TEST(Report, EmptyDataStillMakesAPage) {
  const std::string html = render_report_html(ReportData{});
  EXPECT_NE(html.find("</html>"), std::string::npos);
  EXPECT_EQ(html.find("<svg"), std::string::npos);
}

TEST(Report, BadPreviewNamesTheFile) {
  const std::string dir = testing::make_temp_dir("report");
  ReportData d;
  d.preview_pngs = {dir + "/nope.png"};
  try {
    render_report_html(d);
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("nope.png"), std::string::npos);
  }
  std::ofstream(dir + "/fake.png") << "not a png";
  d.preview_pngs = {dir + "/fake.png"};
  EXPECT_THROW(render_report_html(d), IoError);
}

TEST(Report, MismatchedFeatureSeriesIsAnError) {
  ReportData d;
  d.features.frame = {0, 1, 2};
  d.features.orb_raw = {1, 2};
  EXPECT_THROW(render_report_html(d), Error);
}

TEST(Report, WriteIsAtomicAndComplete) {
  const std::string dir = testing::make_temp_dir("report");
  const ReportData d = full_data(dir);
  write_report_html(dir + "/report.html", d);
  std::ifstream in(dir + "/report.html");
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), render_report_html(d));  // deterministic output
  EXPECT_NE(ss.str().find("</html>"), std::string::npos);
  // A parent that is a file cannot hold the report.
  EXPECT_THROW(write_report_html(dir + "/preview.png/report.html", d), IoError);
}

// A survey in the x/y plane (a camera looking down z): the online estimate
// drifts along +x with time, the final one follows the ground truth.
LoopClosingData loop_data(const ReportData& d) {
  LoopClosingData lc;
  lc.enabled = true;
  lc.loops = 1;
  lc.merges = 1;
  for (size_t i = 0; i < d.estimate.size(); ++i) {
    StampedPose p = d.estimate[i];
    p.T_world_cam.translation().x() += 0.01 * static_cast<double>(i);
    lc.online.push_back(p);
  }
  LoopClosureRow loop;
  loop.kind = "loop";
  loop.frame = 39;
  loop.keyframe = 12;
  loop.matched_keyframe = 1;
  loop.matched_frame = 2;
  loop.inliers = 187;
  loop.correction_m = 0.412;
  loop.correction_deg = 3.1;
  loop.time_ms = 35.2;
  loop.global_ba_ms = 410.0;
  loop.query_position = d.estimate.back().T_world_cam.translation();
  loop.match_position = d.estimate[2].T_world_cam.translation();
  LoopClosureRow merge = loop;
  merge.kind = "merge";
  merge.frame = 30;
  merge.inliers = 95;
  merge.global_ba_ms = kNaNForTest;
  lc.closures = {loop, merge};
  return lc;
}

Trajectory planar_circle(double radius, double phase) {
  Trajectory t = circle(radius, phase);
  for (auto& p : t) {
    const Eigen::Vector3d c = p.T_world_cam.translation();
    p.T_world_cam.translation() = Eigen::Vector3d(c.x(), c.z(), 0.001 * c.y());  // x/y plane, z nearly constant
  }
  return t;
}

TEST(Report, LoopClosureSectionPlotsBothTrajectoriesEdgesAndTheTable) {
  const std::string dir = testing::make_temp_dir("report");
  ReportData d = full_data(dir);
  d.estimate = planar_circle(1.0, 0.0);
  d.ground_truth = planar_circle(1.02, 0.01);
  d.loop_closing = loop_data(d);
  const std::string html = render_report_html(d);
  const std::string lc = section(html, "loop-closure");
  ASSERT_FALSE(lc.empty());
  EXPECT_EQ(count_occurrences(lc, "<svg"), 1);
  // online, final, ground truth, and one polyline per loop edge.
  EXPECT_EQ(count_occurrences(lc, "<polyline"), 5);
  EXPECT_NE(lc.find("stroke=\"#d62728\""), std::string::npos);  // the edges' colour
  // The trajectories lie in x/y: those are the plotted axes, not x/z.
  EXPECT_NE(lc.find(">x [m]<"), std::string::npos);
  EXPECT_NE(lc.find(">y [m]<"), std::string::npos);
  EXPECT_EQ(lc.find(">z [m]<"), std::string::npos);
  EXPECT_NE(lc.find("1 loop closed, 1 map merge"), std::string::npos);
  // The last column: ground-truth distance between frames 39 and 2.
  const double gt_m =
      (d.ground_truth[39].T_world_cam.translation() - d.ground_truth[2].T_world_cam.translation()).norm();
  char gt_cell[32];
  std::snprintf(gt_cell, sizeof(gt_cell), "<td>%.3f</td></tr>", gt_m);
  EXPECT_NE(lc.find("<tr><td>loop</td><td>39</td><td>12</td><td>2</td><td>1</td><td>187</td><td>0.412</td>"
                    "<td>3.10</td><td>35.2</td><td>410.0</td>" + std::string(gt_cell)),
            std::string::npos)
      << lc;
  EXPECT_NE(lc.find("ground-truth distance [m]"), std::string::npos);
  EXPECT_NE(lc.find("<td>merge</td><td>30</td>"), std::string::npos);
  EXPECT_NE(lc.find("<td>n/a</td><td>"), std::string::npos);  // the merge's global BA was not recorded
  EXPECT_NE(lc.find("<td>online (as tracked)</td>"), std::string::npos);
  EXPECT_NE(lc.find("<td>final (corrected)</td>"), std::string::npos);
  EXPECT_EQ(lc.find("class=\"missing\""), std::string::npos);
  // The ATE table gains the online trajectory's row next to the final one.
  EXPECT_NE(section(html, "ate").find("online (as tracked, before loop corrections)"), std::string::npos);
  EXPECT_EQ(count_occurrences(html, "<svg"), count_occurrences(html, "</svg>"));
}

TEST(Report, OnlineAteIsWorseThanTheFinalWhenTheOnlineEstimateDrifted) {
  const std::string dir = testing::make_temp_dir("report");
  ReportData d = full_data(dir);
  d.estimate = planar_circle(1.0, 0.0);
  d.ground_truth = d.estimate;  // the final trajectory is exact
  d.loop_closing = loop_data(d);
  const std::string lc = section(render_report_html(d), "loop-closure");
  EXPECT_NE(lc.find("<tr><td>final (corrected)</td><td>0.000000</td>"), std::string::npos) << lc;
  const size_t at = lc.find("<tr><td>online (as tracked)</td><td>");
  ASSERT_NE(at, std::string::npos);
  EXPECT_GT(std::stod(lc.substr(at + std::string("<tr><td>online (as tracked)</td><td>").size())), 0.01);
}

TEST(Report, LoopClosureSectionSaysWhenNoLoopClosedOrItWasOff) {
  ReportData d;
  d.estimate = circle(1.0, 0.0);
  EXPECT_TRUE(section(render_report_html(d), "loop-closure").empty());  // a run before loop closing
  d.loop_closing = LoopClosingData{};
  d.loop_closing->enabled = false;
  std::string lc = section(render_report_html(d), "loop-closure");
  EXPECT_NE(lc.find("Loop closing off"), std::string::npos) << lc;
  EXPECT_EQ(lc.find("<svg"), std::string::npos);
  d.loop_closing->enabled = true;
  d.loop_closing->online = circle(1.0, 0.05);
  lc = section(render_report_html(d), "loop-closure");
  EXPECT_NE(lc.find("no loop closed"), std::string::npos) << lc;
  EXPECT_EQ(count_occurrences(lc, "<polyline"), 2);  // online and final, no edges
  EXPECT_EQ(lc.find("id=\"closures\""), std::string::npos);
  // No ground truth: no ATE table, and the ATE section is unchanged.
  EXPECT_EQ(lc.find("ATE against ground truth"), std::string::npos);
  EXPECT_EQ(section(render_report_html(d), "ate").find("online"), std::string::npos);
}

TEST(RollPitchYaw, RecoversTheComposedAngles) {
  const double roll = 0.3, pitch = -0.4, yaw = 2.5;
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()))
                                .toRotationMatrix();
  const Eigen::Vector3d rpy = roll_pitch_yaw_deg(R);
  EXPECT_NEAR(rpy[0], roll * 180 / M_PI, 1e-9);
  EXPECT_NEAR(rpy[1], pitch * 180 / M_PI, 1e-9);
  EXPECT_NEAR(rpy[2], yaw * 180 / M_PI, 1e-9);
  EXPECT_NEAR(roll_pitch_yaw_deg(Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace seamesh
