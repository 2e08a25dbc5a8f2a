#include "seamesh/mapping/map_eval.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"
#include "seamesh/core/stats.h"
#include "seamesh/eval/image_metrics.h"
#include "seamesh/eval/map_size.h"
#include "seamesh/mapping/triangle_filter.h"
#include "seamesh/render/rasterizer.h"

namespace seamesh {

namespace {
// No values is NaN (a view without covered pixels has no depth error), not stats.h's 0.
double median_or_nan(const std::vector<double>& v) { return v.empty() ? std::nan("") : median(v); }
}  // namespace

MapSizeReport map_size_report(const TexturedMesh& mesh, const Dataset& dataset, const PinholeCamera& camera,
                              const std::vector<size_t>& frames, const std::vector<Pose>& T_world_cam,
                              double voxel_m) {
  if (frames.size() != T_world_cam.size()) throw Error("map_size_report: frames and poses differ in length");
  MapSizeReport r;
  r.mesh_vertices = mesh.num_vertices();
  r.mesh_triangles = mesh.num_faces();
  r.mesh_geometry_bytes = r.mesh_vertices * 15 + r.mesh_triangles * 13;
  for (size_t k = 0; k < mesh.pages.size(); ++k) r.mesh_texture_bytes += page_file_bytes(mesh, k).size();
  r.mesh_texture_format = mesh.atlas_encoding.format == AtlasEncoding::Format::kJpeg ? "JPEG" : "PNG";
  MapSizeCounter counter(voxel_m);
  for (size_t i = 0; i < frames.size(); ++i) counter.add_keyframe(camera, dataset.load(frames[i]).depth_m, T_world_cam[i]);
  r.frames = frames.size();
  r.cloud_points = counter.points();
  r.cloud_bytes = counter.point_bytes();
  r.voxels = counter.voxels();
  r.voxel_m = voxel_m;
  return r;
}

MeshShapeReport mesh_shape_report(const TexturedMesh& mesh) {
  MeshShapeReport r;
  r.faces = mesh.faces.size();
  // Undirected edges (smaller index first) with the faces that have them.
  std::vector<uint64_t> edges;
  edges.reserve(3 * mesh.faces.size());
  const auto key = [](int a, int b) {
    return (static_cast<uint64_t>(std::min(a, b)) << 32) | static_cast<uint32_t>(std::max(a, b));
  };
  for (const Eigen::Vector3i& f : mesh.faces)
    for (int k = 0; k < 3; ++k) edges.push_back(key(f[k], f[(k + 1) % 3]));
  std::sort(edges.begin(), edges.end());
  const auto shared = [&](int a, int b) {
    const auto [lo, hi] = std::equal_range(edges.begin(), edges.end(), key(a, b));
    return hi - lo > 1;
  };
  for (const Eigen::Vector3i& f : mesh.faces) {
    // A degenerate face (a zero-length edge) counts as 0 degrees.
    const double smallest = min_angle_deg({mesh.positions[f[0]].cast<double>(), mesh.positions[f[1]].cast<double>(),
                                           mesh.positions[f[2]].cast<double>()});
    const auto& e = MeshShapeReport::kBinEdgesDeg;
    const size_t bin = std::min<size_t>(std::upper_bound(e.begin(), e.end(), smallest) - e.begin() - 1, 6);
    ++r.min_angle_faces[bin];
    if (smallest < 10) {
      ++r.slivers;
      r.border_slivers += !shared(f[0], f[1]) || !shared(f[1], f[2]) || !shared(f[2], f[0]);
    }
  }
  return r;
}

FidelityReport evaluate_fidelity(const TexturedMesh& mesh, const Dataset& dataset, const PinholeCamera& camera,
                                 const std::vector<size_t>& frames, const std::vector<Pose>& T_world_cam,
                                 const std::vector<Pose>& T_world_cam_depth,
                                 const std::vector<RollingShutter>& rolling_shutter, const std::string& views_dir) {
  if (frames.size() != T_world_cam.size()) throw Error("evaluate_fidelity: frames and poses differ in length");
  if (!T_world_cam_depth.empty() && T_world_cam_depth.size() != frames.size())
    throw Error("evaluate_fidelity: frames and depth poses differ in length");
  if (!rolling_shutter.empty() && rolling_shutter.size() != frames.size())
    throw Error("evaluate_fidelity: frames and rolling-shutter motions differ in length");
  FidelityReport rep;
  if (mesh.num_faces() == 0) return rep;
  RenderOptions ro;
  ro.color_source = RenderOptions::ColorSource::kAuto;
  const MeshRenderer renderer(mesh, ro);
  RenderOptions ro_geometry;
  ro_geometry.color_source = RenderOptions::ColorSource::kNone;
  const MeshRenderer geometry(mesh, ro_geometry);
  size_t valid_all = 0, covered_all = 0;
  const cv::Mat inside =
      camera.undistort_image(cv::Mat(camera.height(), camera.width(), CV_8UC1, cv::Scalar::all(255))) == 255;
  std::vector<double> cov, psnrs, ssims, derr, psnr_gain, psnr_eroded;
  for (size_t i = 0; i < frames.size(); ++i) {
    const RgbdFrame f = dataset.load(frames[i]);
    const cv::Mat color = camera.undistort_image(f.color);
    const cv::Mat depth = camera.undistort_image(f.depth_m);
    const RollingShutter rs = rolling_shutter.empty() ? RollingShutter{} : rolling_shutter[i];
    const RenderResult rr = renderer.render(camera, T_world_cam[i], rs);
    const RenderResult rd_at_depth =
        T_world_cam_depth.empty() ? RenderResult{} : geometry.render(camera, T_world_cam_depth[i], rs);
    const RenderResult& rdepth = T_world_cam_depth.empty() ? rr : rd_at_depth;
    ViewFidelity v;
    v.frame = static_cast<int>(frames[i]);
    v.stamp_s = dataset.stamp_s(frames[i]);
    std::vector<double> errs;
    for (int y = 0; y < depth.rows; ++y) {
      const float* d = depth.ptr<float>(y);
      const float* rd = rdepth.depth_m.ptr<float>(y);
      const uchar* m = rdepth.mask.ptr<uchar>(y);
      for (int x = 0; x < depth.cols; ++x) {
        if (!(std::isfinite(d[x]) && d[x] >= 0.1f && d[x] <= 10.0f)) continue;
        ++v.valid_depth;
        if (!m[x]) continue;
        ++v.covered_valid;
        errs.push_back(std::abs(static_cast<double>(rd[x]) - d[x]) * 100.0);
      }
    }
    v.coverage = v.valid_depth ? double(v.covered_valid) / v.valid_depth : 0.0;
    v.median_depth_err_cm = median_or_nan(errs);
    if (errs.empty()) {
      v.mean_depth_err_cm = v.p90_depth_err_cm = std::nan("");
    } else {
      double sum = 0;
      for (double x : errs) sum += x;
      v.mean_depth_err_cm = sum / static_cast<double>(errs.size());
      const size_t k = std::min(errs.size() - 1, static_cast<size_t>(std::ceil(0.9 * errs.size())) - 1);
      std::nth_element(errs.begin(), errs.begin() + static_cast<std::ptrdiff_t>(k), errs.end());
      v.p90_depth_err_cm = errs[k];
    }
    // Colour over covered pixels that the real image also shows (the
    // undistorted image has empty corners).
    const cv::Mat mask = rr.mask & inside;
    if (cv::countNonZero(mask) > 0) {
      v.psnr_db = psnr(rr.color, color, mask);
      const cv::Scalar mr = cv::mean(color, mask), mm = cv::mean(rr.color, mask);
      const double sr = mr[0] + mr[1] + mr[2], sm = mm[0] + mm[1] + mm[2];
      v.brightness_ratio = sm > 0 ? sr / sm : std::nan("");
      cv::Mat scaled;
      rr.color.convertTo(scaled, CV_8UC3, std::isfinite(v.brightness_ratio) ? v.brightness_ratio : 1.0);
      v.psnr_gain_db = psnr(scaled, color, mask);
      v.ssim = ssim(rr.color, color, mask);
      cv::Mat eroded;
      cv::erode(mask, eroded, cv::Mat(), cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
      v.psnr_eroded_db = cv::countNonZero(eroded) > 0 ? psnr(rr.color, color, eroded) : std::nan("");
    } else {
      v.psnr_db = v.ssim = v.psnr_gain_db = v.psnr_eroded_db = std::nan("");
    }
    const UncoveredOptions uo;
    cv::Mat kinds;
    v.uncovered = classify_uncovered(depth, rdepth.mask, inside, camera, uo, views_dir.empty() ? nullptr : &kinds);
    v.error_split = split_colour_error(rr.color, color, mask, rr.mask, rr.face_id, depth, uo);
    if (!views_dir.empty()) {
      write_png(fmt::format("{}/uncovered_{:06d}.png", views_dir, v.frame), paint_uncovered(color, kinds));
      write_png(fmt::format("{}/render_{:06d}.png", views_dir, v.frame), rr.color);
    }
    rep.uncovered.add(v.uncovered);
    rep.error_split.add(v.error_split);
    valid_all += v.valid_depth;
    covered_all += v.covered_valid;
    cov.push_back(v.coverage);
    if (std::isfinite(v.psnr_db)) psnrs.push_back(v.psnr_db);
    if (std::isfinite(v.ssim)) ssims.push_back(v.ssim);
    if (std::isfinite(v.psnr_gain_db)) psnr_gain.push_back(v.psnr_gain_db);
    if (std::isfinite(v.psnr_eroded_db)) psnr_eroded.push_back(v.psnr_eroded_db);
    if (std::isfinite(v.median_depth_err_cm)) derr.push_back(v.median_depth_err_cm);
    rep.views.push_back(v);
  }
  rep.median_coverage = median_or_nan(cov);
  rep.pooled_coverage = valid_all ? double(covered_all) / valid_all : 0.0;
  rep.median_psnr_db = median_or_nan(psnrs);
  rep.median_ssim = median_or_nan(ssims);
  rep.median_depth_err_cm = median_or_nan(derr);
  rep.median_psnr_gain_db = median_or_nan(psnr_gain);
  rep.median_psnr_eroded_db = median_or_nan(psnr_eroded);
  return rep;
}

std::vector<size_t> parse_frame_list(const std::string& list, size_t num_frames) {
  if (num_frames == 0) throw Error(fmt::format("--frames '{}': the dataset has no frames", list));
  std::vector<size_t> out;
  const auto bad = [&](const std::string& token, const std::string& why) {
    return Error(fmt::format("--frames '{}': token '{}' {}", list, token, why));
  };
  // A non-negative decimal index, the whole of `text`.
  const auto index = [&](const std::string& token, const std::string& text) {
    if (text.empty() || text.size() > 12 || !std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; }))
      throw bad(token, "is not an index or a range A-B of indices");
    const size_t i = std::stoull(text);
    if (i >= num_frames) throw bad(token, fmt::format("is past the dataset's last frame ({})", num_frames - 1));
    return i;
  };
  size_t start = 0;
  while (start <= list.size()) {
    size_t end = list.find(',', start);
    if (end == std::string::npos) end = list.size();
    std::string token = list.substr(start, end - start);
    token.erase(0, token.find_first_not_of(" \t"));
    token.erase(token.find_last_not_of(" \t") + 1);
    if (token.empty()) throw bad(token, "is empty");
    const size_t dash = token.find('-');
    if (dash == std::string::npos) {
      out.push_back(index(token, token));
    } else {
      const size_t a = index(token, token.substr(0, dash)), b = index(token, token.substr(dash + 1));
      if (b < a) throw bad(token, "is a range that goes down");
      for (size_t i = a; i <= b; ++i) out.push_back(i);
    }
    start = end + 1;
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::string format_map_eval(const MapSizeReport& s, const MeshShapeReport& shape, const FidelityReport& f) {
  std::string o;
  o += fmt::format("Map size ({} frames)\n", s.frames);
  o += fmt::format("  {:<34}{:>14}{:>16}\n", "representation", "primitives", "bytes");
  o += fmt::format("  {:<34}{:>14}{:>16}\n", "mesh vertices (seamesh)", s.mesh_vertices, s.mesh_geometry_bytes);
  o += fmt::format("  {:<34}{:>14}{:>16}\n", "mesh triangles", s.mesh_triangles, "");
  o += fmt::format("  {:<34}{:>14}{:>16}\n", fmt::format("mesh texture atlas ({})", s.mesh_texture_format), "",
                   s.mesh_texture_bytes);
  o += fmt::format("  {:<34}{:>14}{:>16}\n", "point cloud (ORB-SLAM2 dense)", s.cloud_points, s.cloud_bytes);
  o += fmt::format("  {:<34}{:>14}{:>16}\n", fmt::format("voxels ({:g} cm)", s.voxel_m * 100), s.voxels, s.voxels * 9);
  o += fmt::format("  point-cloud points per mesh vertex: {:.0f}x\n", s.points_per_vertex());
  if (s.mesh_geometry_bytes > 0 && s.mesh_texture_bytes > 0)
    o += fmt::format("  atlas bytes per mesh geometry byte: {:.2f}x\n",
                     static_cast<double>(s.mesh_texture_bytes) / static_cast<double>(s.mesh_geometry_bytes));
  o += "Triangle shape: faces by smallest angle (deg)";
  for (size_t k = 0; k < shape.min_angle_faces.size(); ++k)
    o += fmt::format(" [{:g}, {:g}{} {}", MeshShapeReport::kBinEdgesDeg[k], MeshShapeReport::kBinEdgesDeg[k + 1],
                     k + 1 < shape.min_angle_faces.size() ? ")" : "]", shape.min_angle_faces[k]);
  o += fmt::format("\n  under 10 deg: {} of {} faces ({:.2f} %), {} of them on the border\n", shape.slivers,
                   shape.faces, 100 * shape.sliver_share(), shape.border_slivers);
  o += fmt::format("Fidelity ({} rendered views)\n", f.views.size());
  o += fmt::format("  coverage of valid-depth pixels  median {:.1f}%  pooled {:.1f}%\n", 100 * f.median_coverage,
                   100 * f.pooled_coverage);
  o += fmt::format("  median abs depth error          {:.2f} cm\n", f.median_depth_err_cm);
  o += fmt::format("  PSNR over covered pixels        {:.2f} dB (median)\n", f.median_psnr_db);
  o += fmt::format("  SSIM over covered pixels        {:.3f} (median)\n", f.median_ssim);
  o += fmt::format("  (diagnostic) PSNR after one brightness gain per view  {:.2f} dB (median)\n",
                   f.median_psnr_gain_db);
  o += fmt::format("  (diagnostic) PSNR without the mesh outline (mask eroded 1 px)  {:.2f} dB (median)\n",
                   f.median_psnr_eroded_db);
  const UncoveredBreakdown& u = f.uncovered;
  if (u.uncovered > 0) {
    o += fmt::format("  (diagnostic) uncovered valid-depth pixels, all views: {} of {} ({:.2f}%); by kind:", u.uncovered,
                     u.valid, 100.0 * u.uncovered / std::max<size_t>(u.valid, 1));
    for (size_t k = 0; k < u.by_kind.size(); ++k)
      o += fmt::format(" {} {:.1f}%", uncovered_kind_name(static_cast<UncoveredKind>(k)),
                       100.0 * u.by_kind[k] / u.uncovered);
    o += fmt::format("; in regions <= {} px: {:.1f}%\n", UncoveredOptions{}.small_region_px,
                     100.0 * u.in_small_regions / u.uncovered);
  }
  const ErrorSplit& e = f.error_split;
  size_t px_all = 0;
  for (size_t n : e.pixels) px_all += n;
  if (px_all > 0) {
    o += "  (diagnostic) colour error by zone, all views (pixels / share of squared error / PSNR):";
    for (size_t z = 0; z < e.pixels.size(); ++z) {
      const ErrorZone zone = static_cast<ErrorZone>(z);
      o += fmt::format(" {} {:.1f}% / {:.1f}% / {:.2f} dB", error_zone_name(zone), 100.0 * e.pixels[z] / px_all,
                       100.0 * e.error_share(zone), e.psnr_db(zone));
    }
    o += "\n";
  }
  return o;
}

}  // namespace seamesh
