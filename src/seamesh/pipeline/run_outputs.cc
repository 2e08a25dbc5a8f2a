#include "seamesh/pipeline/run_outputs.h"

#include "seamesh/pipeline/provenance_json.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "seamesh/core/atomic_file.h"
#include "seamesh/core/memory.h"
#include "seamesh/core/provenance.h"
#include "seamesh/core/stats.h"
#include "seamesh/render/rasterizer.h"
#include "seamesh/report/report_data_io.h"

namespace fs = std::filesystem;

namespace seamesh {
namespace {

nlohmann::json stats_json(const ErrorStats& s) {
  return {{"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median}, {"std", s.std},
          {"min", s.min},   {"max", s.max},   {"sse", s.sse}};
}

RpeRow rpe_row(const std::string& delta, const RpeResult& r) {
  RpeRow row;
  row.delta = delta;
  row.trans_rmse_m = r.trans_m.rmse;
  row.trans_mean_m = r.trans_m.mean;
  row.trans_median_m = r.trans_m.median;
  row.trans_max_m = r.trans_m.max;
  row.rot_rmse_deg = r.rot_deg.rmse;
  row.rot_mean_deg = r.rot_deg.mean;
  row.rot_median_deg = r.rot_deg.median;
  row.rot_max_deg = r.rot_deg.max;
  row.pairs = r.pairs;
  return row;
}

}  // namespace

void write_timings_csv(const std::string& path, const std::vector<FrameRecord>& records) {
  std::string t = "frame,stamp,enhance_ms,track_ms,map_ms,total_ms,latency_ms,queue_depth,drop,rss_mb\n";
  for (const auto& r : records)
    t += fmt::format("{},{:.6f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{},{},{:.1f}\n", r.frame, r.stamp_s, r.enhance_ms,
                     r.track_ms + r.local_mapping_ms, r.map_ms, r.total_ms(), r.latency_ms, r.queue_depth,
                     r.drop.empty() ? "none" : r.drop, r.rss_mb);
  write_file_atomic(path, t);
}

void record_track_result(const TrackResult& r, FrameRecord* rec) {
  rec->processed = true;
  rec->track_ms = r.track_ms;
  rec->track_cpu_ms = r.track_cpu_ms;
  rec->map_wait_ms = r.map_wait_ms;
  rec->core_wait_ms = r.core_wait_ms;
  rec->local_mapping_ms = r.local_mapping_ms;
  rec->state = r.state;
  rec->reason = r.reason;
  rec->method = r.method;
  rec->features = r.features;
  rec->matches = r.matches;
  rec->inliers = r.inliers;
  rec->depth_pairs = r.depth_pairs;
  rec->keyframe_id = r.new_keyframe ? r.keyframe_id : -1;
  rec->tracked = r.T_world_cam.has_value();
  if (r.T_world_cam) rec->T_world_cam_online = *r.T_world_cam;
  rec->rss_mb = resident_set_mb();
}

void write_tracking_csv(const std::string& path, const std::vector<FrameRecord>& records,
                        const std::string& track_image_mode) {
  std::string k =
      "frame,stamp,state,reason,features,matches,inliers,keyframe,track_ms,local_mapping_ms,track_image,track_gain,"
      "track_lo,method,event,track_cpu_ms,map_wait_ms,core_wait_ms,depth_pairs\n";
  for (const auto& r : records) {
    if (!r.processed) continue;
    std::string reason = r.reason;
    std::replace(reason.begin(), reason.end(), ',', ';');
    k += fmt::format("{},{:.6f},{},{},{},{},{},{},{:.3f},{:.3f},{},{:.4f},{:.2f},{},{},{:.3f},{:.3f},{:.3f},{}\n", r.frame, r.stamp_s,
                     to_string(r.state), reason, r.features, r.matches, r.inliers, r.keyframe_id, r.track_ms,
                     r.local_mapping_ms, track_image_mode, r.track_gain, r.track_lo,
                     r.method.empty() ? "none" : r.method, r.event, r.track_cpu_ms, r.map_wait_ms, r.core_wait_ms,
                     r.depth_pairs);
  }
  write_file_atomic(path, k);
}

void summarise_records(const std::vector<FrameRecord>& records, RunSummary* s) {
  std::vector<double> e, t, m, tot, inl, lat;
  s->dropped = s->forced_drops = s->map_dropped = 0;
  for (const auto& r : records) {
    if (r.drop == kDropMappingBehind) ++s->map_dropped;
    if (!r.processed) {
      ++s->dropped;
      if (r.drop == kDropForced) ++s->forced_drops;
      continue;
    }
    if (r.tracked) {
      inl.push_back(r.inliers);
      lat.push_back(r.latency_ms);
    }
    e.push_back(r.enhance_ms);
    t.push_back(r.track_ms + r.local_mapping_ms);
    if (r.mapped) m.push_back(r.map_ms);
    tot.push_back(r.total_ms());
  }
  s->median_enhance_ms = median(e);
  s->median_track_ms = median(t);
  s->median_map_ms = median(m);
  s->median_total_ms = median(tot);
  s->median_inliers = median(inl);
  s->median_latency_ms = median(lat);
  s->p99_latency_ms = quantile(lat, 0.99);
}

Trajectory ground_truth_in_estimate_world(const Trajectory& estimate, const Trajectory& gt, const AteResult& ate) {
  const Similarity S = align_by_poses(estimate, gt, ate.pairs).value_or(ate.alignment);
  Trajectory out;
  for (const auto& p : gt) {
    StampedPose q = p;
    q.T_world_cam.translation() = S.R * p.T_world_cam.translation() + S.t;
    q.T_world_cam.linear() = S.R * p.T_world_cam.linear();
    out.push_back(q);
  }
  return out;
}

nlohmann::json provenance_json(const std::string& settings_source) {
  const Provenance& pv = provenance();
  return {{"version", pv.version},     {"git_commit", pv.git_commit}, {"command_line", pv.command_line},
          {"start_time_utc", pv.start_time_utc}, {"host", pv.host}, {"cpus", pv.cpus},
          {"settings", settings_source}};
}

void write_summary_json(const std::string& path, const RunSummary& s, const RunContext& c) {
  const PinholeCamera& cam = c.camera;
  const PipelineOptions& o = c.options;
  const MapOutputPaths& paths = c.mesh;
  const MapSizeCounter& map_size = *c.map_size;
  nlohmann::json j;
  j["provenance"] = provenance_json(c.settings_source);
  j["frame_range"] = {{"first", o.first_frame}, {"last", o.last_frame < 0 ? nlohmann::json(nullptr) : nlohmann::json(o.last_frame)}};
  j["dataset"] = c.dataset->root();
  j["format"] = c.dataset->format();
  j["enhance"] = s.enhance_method;
  j["mode"] = o.realtime ? "realtime" : "sequential";
  j["camera"] = {{"width", cam.width()}, {"height", cam.height()}, {"fx", cam.fx()},
                 {"fy", cam.fy()},       {"cx", cam.cx()},         {"cy", cam.cy()}};
  j["frames"] = s.frames;
  j["processed"] = s.processed;
  j["tracked"] = s.tracked;
  j["lost"] = s.lost;
  j["rate"] = o.rate;
  j["dropped"] = s.dropped;
  j["map_dropped"] = s.map_dropped;
  j["drops"] = {{kDropForced, s.forced_drops},
                {kDropTrackingBehind, s.dropped - s.forced_drops},
                {kDropMappingBehind, s.map_dropped}};
  j["latency_ms"] = {{"median", s.median_latency_ms}, {"p99", s.p99_latency_ms}};
  j["interrupted"] = s.interrupted;
  j["on_bad_frame"] = to_string(o.on_bad_frame);
  j["skipped_frames"] = s.skipped;
  if (s.error)
    j["error"] = {{"frame", s.error->frame}, {"message", s.error->message}};
  else
    j["error"] = nullptr;
  j["keyframes"] = s.keyframes;
  j["mesh"] = {{"vertices", paths.vertices}, {"triangles", paths.triangles}, {"atlas_pages", paths.pages}};
  j["map_size"] = {{"keyframes", map_size.keyframes()},
                   {"point_cloud_points", map_size.points()},
                   {"voxels_1cm", map_size.voxels()},
                   {"voxels_1cm_estimated", !map_size.voxels_exact()}};
  j["median_ms"] = {{"enhance", s.median_enhance_ms},
                    {"track", s.median_track_ms},
                    {"map", s.median_map_ms},
                    {"total", s.median_total_ms}};
  if (s.median_stereo_ms > 0) j["median_ms"]["stereo_depth"] = s.median_stereo_ms;
  j["median_inliers"] = s.median_inliers;
  j["wall_s"] = s.wall_s;
  j["peak_rss_mb"] = peak_resident_set_mb();
  {
    nlohmann::json closures = nlohmann::json::array();
    int loops = 0, merges = 0;
    for (const auto& c : s.loop_closures) {
      const auto& e = c.event;
      (e.kind == "merge" ? merges : loops) += 1;
      closures.push_back({{"kind", e.kind},
                          {"frame", e.frame_id},
                          {"stamp", e.stamp_s},
                          {"keyframe", e.keyframe_id},
                          {"matched_keyframe", e.matched_keyframe_id},
                          {"matched_frame", e.matched_frame_id},
                          {"inliers", e.inliers},
                          {"correction_m", e.correction_m},
                          {"correction_deg", e.correction_deg},
                          {"time_ms", e.time_ms},
                          {"global_ba_ms", e.global_ba_ms},
                          {"keyframes_moved", e.keyframes_moved},
                          {"points_fused", e.points_fused},
                          {"query_position", {c.query_position.x(), c.query_position.y(), c.query_position.z()}},
                          {"match_position", {c.match_position.x(), c.match_position.y(), c.match_position.z()}}});
    }
    j["loop_closing"] = {{"enabled", s.loop_closing}, {"loops", loops}, {"merges", merges}, {"closures", closures}};
  }
  if (s.ate) {
    j["ate"] = stats_json(s.ate->stats);
    j["ate"]["matched"] = s.ate->matched;
    j["ate"]["align"] = "se3";
  } else {
    j["ate"] = nullptr;
  }
  // "rpe": per delta, translation (m) and rotation (deg) stats and the pair count; null when not computed.
  auto rpe_json = [](const std::optional<RpeResult>& r) -> nlohmann::json {
    if (!r) return nullptr;
    return {{"trans_m", stats_json(r->trans_m)}, {"rot_deg", stats_json(r->rot_deg)}, {"pairs", r->pairs}};
  };
  j["rpe"] = {{"delta_1_frame", rpe_json(s.rpe_1_frame)}, {"delta_1_s", rpe_json(s.rpe_1_s)}};
  j["previews"] = nlohmann::json::array();
  for (const auto& p : c.previews)
    j["previews"].push_back({{"file", "previews/" + fs::path(p.path).filename().string()}, {"caption", p.caption}});
  write_file_atomic(path, j.dump(2) + "\n");
}

void write_run_report(const std::string& path, const RunSummary& s, const RunContext& c, const Settings& settings,
                      const std::vector<FrameRecord>& records, const Trajectory& estimate,
                      const Trajectory& gt_aligned, const FeatureCounts& features,
                      const std::vector<AteRow>& compare_ate, const std::vector<PreviewImage>& previews) {
  const PipelineOptions& o = c.options;
  const MapOutputPaths& paths = c.mesh;
  const MapSizeCounter& map_size = *c.map_size;
  ReportData d;
  d.title = fmt::format("seamesh report: {}", fs::path(c.dataset->root()).filename().string());
  d.dataset = c.dataset->root();
  d.settings_text = settings.effective_yaml();
  d.summary = {{"frames", std::to_string(s.frames)},
               {"tracked", std::to_string(s.tracked)},
               {"lost", std::to_string(s.lost)},
               {"skipped (bad)", std::to_string(s.skipped)},
               {"keyframes", std::to_string(s.keyframes)},
               {"enhancement", s.enhance_method},
               {"mode", o.realtime ? fmt::format("real-time at {}x the recorded rate", o.rate) : "sequential"},
               {"dropped before tracking",
                fmt::format("{} ({} forced, {} tracking behind)", s.dropped, s.forced_drops, s.dropped - s.forced_drops)},
               {"meshing dropped (mesh stage behind)", std::to_string(s.map_dropped)},
               {"latency, arrival to pose",
                fmt::format("{:.1f} ms median, {:.1f} ms p99", s.median_latency_ms, s.p99_latency_ms)},
               {"median total ms/frame", fmt::format("{:.2f}", s.median_total_ms)}};
  for (const auto& r : records)
    d.timings.push_back({r.frame, r.stamp_s, r.enhance_ms, r.track_ms + r.local_mapping_ms, r.map_ms});
  d.estimate = estimate;
  d.ground_truth = gt_aligned;
  d.features = features;
  MapSizeTable t;
  t.mesh_vertices = paths.vertices;
  t.mesh_triangles = paths.triangles;
  std::error_code ec;
  const auto bytes = fs::file_size(paths.ply, ec);
  if (!ec) t.mesh_bytes = bytes;
  t.point_cloud_points = map_size.points();
  t.point_cloud_bytes = map_size.point_bytes();
  t.voxels_1cm = map_size.voxels();
  t.voxels_estimated = !map_size.voxels_exact();
  t.voxel_bytes = map_size.voxel_bytes();
  d.map_size = t;
  if (auto row = ate_row(s)) d.ate.push_back(*row);
  for (const auto& r : compare_ate) d.ate.push_back(r);
  for (const auto& [name, r] : {std::pair{"1 frame", &s.rpe_1_frame}, std::pair{"1 s", &s.rpe_1_s}})
    if (*r) d.rpe.push_back(rpe_row(name, **r));
  for (const auto& p : previews) {
    d.preview_pngs.push_back(p.path);
    d.preview_captions.push_back(p.caption);
  }
  // Read back from summary.json and trajectory_online.tum, written before
  // the report, as `seamesh report` reads a run folder.
  d.loop_closing = read_loop_closing(fs::path(path).parent_path().string());
  write_report_html(path, d);
}

std::vector<PreviewImage> write_previews(const std::string& out_dir, const MeshMapper& mapper, int width, int height,
                                         const Trajectory& keyframes, const Trajectory& trajectory) {
  return write_previews(out_dir, mapper.build_mesh(TextureSource::kEnhanced), width, height, keyframes, trajectory);
}

std::vector<PreviewImage> write_previews(const std::string& out_dir, const TexturedMesh& mesh, int width, int height,
                                         const Trajectory& keyframes, const Trajectory& trajectory) {
  std::vector<PreviewImage> out;
  if (mesh.num_faces() == 0) return out;
  ensure_directory((fs::path(out_dir) / "previews").string());
  // (a) the first keyframe's orientation, set back until the mesh fits (an
  // oblique orbit when no keyframe is known); (b) straight down, framed to the mesh.
  const PreviewCamera views[2] = {
      keyframes.empty() ? choose_preview_camera(mesh, width, height)
                        : frame_mesh_camera(mesh, keyframes.front().T_world_cam.linear(), width, height),
      preview_camera_from_above(mesh, width, height)};
  const char* const labels[2] = {"first keyframe's view", "from above"};
  const char* const captions[2] = {
      "From the first keyframe's orientation, set back to frame the whole mesh; orange: the camera path (ring: start)",
      "From above, framed to the mesh; orange: the camera path (ring: start)"};
  std::vector<Eigen::Vector3d> path;
  for (const auto& p : trajectory.empty() ? keyframes : trajectory) path.push_back(p.T_world_cam.translation());
  const MeshRenderer renderer(mesh, preview_render_options());
  const Eigen::Vector3d centre = mesh_center(mesh);
  for (int k = 0; k < 2; ++k) {
    RenderResult r = renderer.render(views[k].camera, views[k].T_world_cam);
    draw_trajectory(&r.color, views[k], path, {12, 137, 232});
    const double depth_m = (views[k].T_world_cam.inverse() * centre).z();
    const double bar_m = draw_caption(&r.color, views[k], depth_m, labels[k]);
    const std::string p = (fs::path(out_dir) / "previews" / fmt::format("preview_{}.png", k)).string();
    write_png(p, r.color);
    out.push_back({p, bar_m > 0 ? fmt::format("{}; scale bar {:g} m at the mesh's centre", captions[k], bar_m)
                                : std::string(captions[k])});
  }
  return out;
}

}  // namespace seamesh
