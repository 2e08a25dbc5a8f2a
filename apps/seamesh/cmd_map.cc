// `seamesh map`: the mesh mapper alone, on a dataset with poses from
// elsewhere (ground truth, another SLAM system), and `seamesh eval map`:
// map size against point-cloud / voxel maps and rendering fidelity.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <tuple>
#include <nlohmann/json.hpp>

#include "command.h"
#include "dataset_args.h"
#include "seamesh/core/atomic_file.h"
#include "seamesh/core/camera_settings.h"
#include "seamesh/pipeline/progress.h"
#include "seamesh/pipeline/provenance_json.h"
#include "seamesh/pipeline/pipeline_options.h"
#include "seamesh/pipeline/run_outputs.h"
#include "seamesh/pipeline/settings_reference.h"
#include "seamesh/report/report.h"
#include "seamesh/core/error.h"
#include "seamesh/core/stats.h"
#include "seamesh/core/timer.h"
#include "seamesh/io/dataset.h"
#include "seamesh/io/trajectory_io.h"
#include "seamesh/mapping/map_eval.h"
#include "seamesh/mapping/map_outputs.h"
#include "seamesh/mapping/mesh_readers.h"
#include "seamesh/mapping/offline_mapping.h"
#include "seamesh/water/enhancer.h"

namespace fs = std::filesystem;

namespace seamesh::cli {
namespace {

struct MapArgs {
  DatasetArgs d;  // DATASET and the shared dataset options
  std::string poses, json, mesh, render_frames, views_out;
  int every = 5;
  int save_every_frames = 0, save_every_old = 0;
  bool holdout = false;
  bool depth_time = false;
  double depth_delay_s = 0.0;
};

void add_common(CLI::App* c, MapArgs& a, const DatasetOptionText& out_text) {
  c->add_option("DATASET", a.d.dataset, "Dataset folder (TUM, ICL-NUIM, FLSea or plain folder)")->required();
  c->add_option("--poses", a.poses, "Camera poses T_world_cam (TUM, KITTI or EuRoC file)")
      ->required()
      ->check(CLI::ExistingFile);
  // --enhance: without it the images are mapped as they are, whatever Enhance.method says.
  add_dataset_options(c, a.d, kOptAll, out_text);
  c->add_flag("--depth-time", a.depth_time,
              "Back-project depth with the pose at the depth image's own stamp (colour: the colour stamp's)");
  c->add_option("--depth-delay", a.depth_delay_s,
                "With --depth-time: the depth image was captured this many seconds before its stamp (a sensor "
                "calibration; default 0)");
}

// The dataset-mapping options the common arguments choose.
OfflineMapOptions offline_options(const MapArgs& a) {
  OfflineMapOptions run;
  run.depth_time_poses = a.depth_time;
  run.depth_stamp_offset_s = -a.depth_delay_s;
  return run;
}

struct Setup {
  Settings settings;
  std::unique_ptr<Dataset> dataset;
  PinholeCamera camera;
  MappingOptions mapping;
  std::unique_ptr<Enhancer> enhancer;
  Trajectory poses;
  size_t first = 0, last = 0;  // the frame range, [first, last)
};

// `command`: "map" or "eval map", for the messages.
Setup prepare(const MapArgs& a, const std::string& command) {
  Setup s;
  s.settings = dataset_settings(a.d);
  s.dataset = open_dataset(a.d.dataset, read_dataset_options(s.settings));
  std::tie(s.first, s.last) = frame_range(s.settings, s.dataset->size(), command, a.d.dataset);
  if (!s.dataset->has_depth())
    throw Error(fmt::format("dataset '{}' ({} layout) is a stereo pair without depth: `seamesh map` reads depth "
                            "from the dataset; `seamesh run` computes it from the pair",
                            a.d.dataset, s.dataset->format()));
  if (has_camera(s.settings)) {
    s.camera = read_camera(s.settings);
  } else if (auto cam = s.dataset->default_camera()) {
    s.camera = *cam;
  } else {
    throw SettingsError(fmt::format("no camera: give --settings with Camera.fx/fy/cx/cy/width/height ({} has no "
                                    "published camera)", a.d.dataset));
  }
  s.mapping = read_mapping_options(s.settings);
  if (!a.d.enhance.empty() && a.d.enhance != "none") {
    EnhanceOptions eo = read_enhance_options(s.settings);
    eo.method = a.d.enhance;
    s.enhancer = make_enhancer(eo);
    spdlog::info("enhancement: {}", s.enhancer->name());
  }
  s.poses = read_trajectory(a.poses);
  if (s.poses.empty()) throw IoError(a.poses + ": no poses");
  spdlog::info("camera: {}", s.camera.describe());
  spdlog::info("{} poses from {}", s.poses.size(), a.poses);
  report_unused_keys(s.settings, command);
  return s;
}

OfflineMapResult run_mapping(Setup& s, const OfflineMapOptions& base, const std::string& command) {
  OfflineMapOptions run = base;
  run.first = s.first;
  run.last = s.last;
  if (s.enhancer) {
    Enhancer* e = s.enhancer.get();
    run.enhance = [e](const RgbdFrame& f) { return e->enhance(f.color, f.depth_m); };
  }
  const size_t first = s.first;
  const auto user = base.on_frame;
  Progress progress(command, s.last - s.first);
  run.on_frame = [first, user, &progress](const OfflineMapResult& r) {
    const MappingFrameStats& st = r.stats.back();
    progress.update(st.frame + 1 - first, fmt::format("mesh {} vertices, {} triangles", st.vertices, st.triangles));
    if (user) user(r);
  };
  OfflineMapResult r = map_with_poses(*s.dataset, s.camera, s.mapping, PoseLookup(s.poses), run);
  progress.finish();
  if (r.skipped_no_pose > 0)
    spdlog::warn("{} frames skipped: no pose within {} s", r.skipped_no_pose, run.max_pose_dt_s);
  if (r.stats.empty()) throw Error("no frame of the dataset has a pose within 0.02 s: check the trajectory's stamps");
  return r;
}

// The map's files (map_outputs.h) and trajectory.tum: the poses the frames
// were mapped with (with Mapping.refine_poses the refined ones), so that
// `eval map --mesh OUT/mesh.obj --poses OUT/trajectory.tum` renders the
// views where the map puts them.
MapOutputPaths write_map_folder(const std::string& out, const OfflineMapResult& r) {
  const MapOutputPaths p = write_map_outputs(out, *r.mapper, r.trajectory, r.stats);
  write_tum((fs::path(out) / "trajectory.tum").string(), r.trajectory);
  return p;
}

double median_ms(const std::vector<MappingFrameStats>& st) {
  std::vector<double> t;
  for (const auto& s : st) t.push_back(s.time_ms);
  return median(t);
}

// summary.json of `seamesh map`: run's provenance block and the counts that
// apply to mapping alone.
void write_map_summary(const std::string& path, const MapArgs& a, const Setup& s, const OfflineMapResult& r,
                       const MapOutputPaths& p, double wall_s) {
  nlohmann::json j;
  j["command"] = "map";
  j["provenance"] = provenance_json(s.settings.source());
  j["frame_range"] = {{"first", s.first}, {"last", s.last}};
  j["dataset"] = s.dataset->root();
  j["format"] = s.dataset->format();
  j["poses"] = a.poses;
  j["enhance"] = s.enhancer ? s.enhancer->name() : "none";
  j["camera"] = {{"width", s.camera.width()}, {"height", s.camera.height()}, {"fx", s.camera.fx()},
                 {"fy", s.camera.fy()},       {"cx", s.camera.cx()},         {"cy", s.camera.cy()}};
  j["frames"] = s.last - s.first;
  j["mapped"] = r.stats.size();
  j["skipped_no_pose"] = r.skipped_no_pose;
  j["mesh"] = {{"vertices", p.vertices}, {"triangles", p.triangles}, {"atlas_pages", p.pages}};
  j["median_ms"] = {{"map", median_ms(r.stats)}};
  j["wall_s"] = wall_s;
  write_file_atomic(path, j.dump(2) + "\n");
}

// report.html of `seamesh map`: the summary, meshing times, the poses and preview renders.
// Returns the previews written.
std::vector<std::string> write_map_report(const std::string& path, const Setup& s, const OfflineMapResult& r,
                                          const MapOutputPaths& p, const std::string& out) {
  ReportData d;
  d.title = fmt::format("seamesh map: {}", fs::path(s.dataset->root()).filename().string());
  d.dataset = s.dataset->root();
  d.settings_text = s.settings.effective_yaml();
  d.summary = {{"frames", std::to_string(s.last - s.first)},
               {"mapped", std::to_string(r.stats.size())},
               {"skipped (no pose)", std::to_string(r.skipped_no_pose)},
               {"enhancement", s.enhancer ? s.enhancer->name() : "none"},
               {"mesh", fmt::format("{} vertices, {} triangles, {} atlas pages", p.vertices, p.triangles, p.pages)},
               {"median map ms/frame", fmt::format("{:.2f}", median_ms(r.stats))}};
  for (const auto& st : r.stats) d.timings.push_back({st.frame, st.stamp, 0.0, 0.0, st.time_ms, 0.0});
  d.estimate = r.trajectory;
  const PipelineOptions po = read_pipeline_options(s.settings);
  for (const PreviewImage& pv : write_previews(out, *r.mapper, po.preview_width, po.preview_height, {}, r.trajectory)) {
    d.preview_pngs.push_back(pv.path);
    d.preview_captions.push_back(pv.caption);
  }
  write_report_html(path, d);
  return d.preview_pngs;
}

const Registrar kRegistrar(40, [](CLI::App& app) {
  // ---- seamesh map
  auto a = std::make_shared<MapArgs>();
  CLI::App* map = app.add_subcommand("map", "Build the textured mesh map of a dataset from given poses");
  add_common(map, *a, DatasetOptionText{});
  map->add_option("--save-every-frames", a->save_every_frames,
                  "Also write the map every K mapped frames (atomic files: an interrupted run leaves a valid map)");
  map->add_option("--save-every", a->save_every_old, "Deprecated: --save-every-frames (run's --save-every counts keyframes)");
  map->callback([a] {
    check_out_folder(a->d.out, a->d.overwrite, a->d.dataset);
    if (a->save_every_old > 0) {
      spdlog::warn("map: --save-every is deprecated (it counts mapped frames, run's counts keyframes); use "
                   "--save-every-frames {}", a->save_every_old);
      if (a->save_every_frames <= 0) a->save_every_frames = a->save_every_old;
    }
    Stopwatch wall;
    Setup s = prepare(*a, "map");
    const std::string out = a->d.out;
    prepare_out_folder(out, a->d.overwrite, a->d.dataset);
    OfflineMapOptions run = offline_options(*a);
    if (a->save_every_frames > 0) {
      const int k = a->save_every_frames;
      run.on_frame = [k, out](const OfflineMapResult& r) {
        if (r.stats.size() % static_cast<size_t>(k) == 0) write_map_folder(out, r);
      };
    }
    const OfflineMapResult r = run_mapping(s, run, "map");
    const MapOutputPaths p = write_map_folder(out, r);
    s.settings.write_effective((fs::path(out) / "settings.yaml").string());
    write_map_summary((fs::path(out) / "summary.json").string(), *a, s, r, p, wall.elapsed_ms() / 1000.0);
    const std::vector<std::string> previews = write_map_report((fs::path(out) / "report.html").string(), s, r, p, out);
    // Every file written, the OBJ's material and atlas pages included.
    std::vector<std::string> written = {p.ply};
    written.insert(written.end(), p.obj_files.begin(), p.obj_files.end());
    written.push_back(p.glb);
    if (!p.glb_raw.empty()) written.push_back(p.glb_raw);
    for (const char* f : {"mapping.csv", "trajectory.tum", "settings.yaml", "summary.json", "report.html"})
      written.push_back((fs::path(out) / f).string());
    written.insert(written.end(), previews.begin(), previews.end());
    std::string list;
    for (const auto& f : written) list += fmt::format("{}{}\n", list.empty() ? "  wrote            " : "                   ", f);
    std::cout << fmt::format(
        "seamesh map: {} frames mapped, {} skipped without pose, median {:.2f} ms/frame\n"
        "  mesh             {} vertices, {} triangles, {} atlas pages\n{}",
        r.stats.size(), r.skipped_no_pose, median_ms(r.stats), p.vertices, p.triangles, p.pages, list);
  });

  // ---- seamesh eval map
  auto e = std::make_shared<MapArgs>();
  CLI::App* ev = eval_subcommand(app)->add_subcommand(
      "map", "Map size (mesh vs point cloud vs 1 cm voxels) and fidelity (render at every k-th frame vs real)");
  DatasetOptionText ev_out;
  ev_out.out = "Also write the map outputs here";
  ev_out.out_required = false;
  add_common(ev, *e, ev_out);
  CLI::Option* every =
      ev->add_option("--every", e->every, "Render at every k-th frame")->capture_default_str()->check(CLI::PositiveNumber);
  ev->add_option("--render-frames", e->render_frames,
                 "Render at these frames instead (dataset indices, comma-separated indices and inclusive ranges, "
                 "e.g. 0-99,400-450; a --frames value without ':' is read as this, deprecated)")
      ->excludes(every);
  ev->add_flag("--holdout", e->holdout, "Do not map the rendered frames (fidelity on unseen views)");
  ev->add_option("--json", e->json, "Write the figures to this JSON file");
  ev->add_option("--views-out", e->views_out,
                 "Write each rendered view here (created): render_FRAME.png, and uncovered_FRAME.png, the real image "
                 "with its uncovered valid-depth pixels painted by kind (border yellow, depth hole blue, depth edge "
                 "red, oblique magenta, far cyan, other green)");
  ev->add_option("--mesh", e->mesh,
                 "Evaluate this saved mesh (mesh.obj, or mesh.ply for vertex colours) of an output folder instead of "
                 "mapping; --poses are then the poses it was built with (e.g. the folder's trajectory.tum)")
      ->check(CLI::ExistingFile);
  ev->callback([e, every] {
    // The old --frames LIST (rendered frames) is told from the range A:B by its missing ':'.
    if (!e->d.frames.empty() && e->d.frames.find(':') == std::string::npos) {
      if (!e->render_frames.empty()) throw Error("eval map: --frames without ':' is the old --render-frames; give one");
      spdlog::warn("eval map: --frames {} (a frame list) is deprecated: use --render-frames {} (--frames A:B is the "
                   "range mapped, as in every command)", e->d.frames, e->d.frames);
      e->render_frames = e->d.frames;
      e->d.frames.clear();
    }
    if (!e->render_frames.empty() && every->count() > 0)
      throw Error("eval map: --render-frames and --every exclude each other");
    check_out_folder(e->d.out, e->d.overwrite, e->d.dataset);
    Setup s = prepare(*e, "eval map");
    OfflineMapOptions run = offline_options(*e);
    const int k = e->every;
    if (e->holdout && !e->mesh.empty())
      throw Error("--holdout maps without the rendered frames: it cannot be used with --mesh (a mesh already made)");
    if (!e->mesh.empty() && !e->d.out.empty()) throw Error("--out writes a new map: it cannot be used with --mesh");
    // The rendered frames: --render-frames, else every k-th of the range.
    std::vector<char> rendered(s.dataset->size(), 0);
    if (!e->render_frames.empty()) {
      for (size_t i : parse_frame_list(e->render_frames, s.dataset->size())) rendered[i] = 1;
    } else {
      for (size_t i = s.first; i < s.last; i += static_cast<size_t>(k)) rendered[i] = 1;
    }
    if (e->holdout) run.use_frame = [&rendered](size_t i) { return i >= rendered.size() || !rendered[i]; };
    const PoseLookup lookup(s.poses);
    OfflineMapResult r;
    TexturedMesh mesh;
    std::vector<size_t> cloud_frames;
    std::vector<Pose> cloud_poses;
    if (e->mesh.empty()) {
      r = run_mapping(s, run, "eval map");
      mesh = r.mapper->build_mesh(r.mapper->has_texture(TextureSource::kEnhanced) ? TextureSource::kEnhanced
                                                                                 : TextureSource::kRaw);
      cloud_frames = r.frames;
      for (const auto& p : r.trajectory) cloud_poses.push_back(p.T_world_cam);
    } else {
      mesh = read_mesh(e->mesh);
      spdlog::info("{}: {} vertices, {} triangles, {} atlas pages", e->mesh, mesh.num_vertices(), mesh.num_faces(),
                   mesh.pages.size());
      // The point cloud of the same frames: every frame with a pose.
      for (size_t i = s.first; i < s.last; ++i)
        if (const auto T = lookup.at(s.dataset->stamp_s(i), run.max_pose_dt_s)) {
          cloud_frames.push_back(i);
          cloud_poses.push_back(*T);
        }
      if (cloud_frames.empty())
        throw Error("no frame of the dataset has a pose within 0.02 s: check the trajectory's stamps");
    }
    const MapSizeReport size = map_size_report(mesh, *s.dataset, s.camera, cloud_frames, cloud_poses);
    const MeshShapeReport shape = mesh_shape_report(mesh);
    std::vector<size_t> views;
    std::vector<Pose> view_poses, view_depth_poses;
    std::vector<RollingShutter> view_rs;
    const double line_s = s.mapping.rolling_shutter_line_s;
    // A map made here is rendered where it puts each view (with
    // Mapping.refine_poses, at the refined poses); a saved one at --poses.
    const auto view_pose = [&](double stamp) {
      return e->mesh.empty() ? pose_in_map(r, lookup, stamp) : lookup.at(stamp, 0.02);
    };
    for (size_t i = 0; i < s.dataset->size(); ++i)
      if (!rendered[i]) {
        continue;
      } else if (const auto T = view_pose(s.dataset->stamp_s(i))) {
        views.push_back(i);
        view_poses.push_back(*T);
        // The real depth is compared at its own stamp (as it was mapped).
        const auto Td = view_pose(s.dataset->load(i).depth_stamp_s + run.depth_stamp_offset_s);
        view_depth_poses.push_back(Td ? *Td : *T);
        // A rolling-shutter camera (Mapping.rolling_shutter) is rendered as one.
        view_rs.push_back(rolling_shutter_at(lookup, s.dataset->stamp_s(i), s.camera, line_s));
      }
    // Fidelity against the images the texture came from: enhanced ones are
    // not in the dataset, so the comparison is with the raw images; with
    // --enhance it measures the enhancement as well.
    if (!e->views_out.empty()) fs::create_directories(e->views_out);
    const FidelityReport fid =
        evaluate_fidelity(mesh, *s.dataset, s.camera, views, view_poses,
                          run.depth_time_poses ? view_depth_poses : std::vector<Pose>{},
                          line_s != 0 ? view_rs : std::vector<RollingShutter>{}, e->views_out);
    if (e->mesh.empty())
      std::cout << fmt::format("seamesh eval map: {} frames mapped ({}), median {:.2f} ms/frame\n", r.stats.size(),
                               e->holdout ? "rendered frames held out" : "all frames", median_ms(r.stats));
    else
      std::cout << fmt::format("seamesh eval map: {} (saved mesh), rendered at the poses of {}\n", e->mesh, e->poses);
    std::cout << format_map_eval(size, shape, fid);
    if (!e->d.out.empty()) {
      prepare_out_folder(e->d.out, e->d.overwrite, e->d.dataset);
      write_map_folder(e->d.out, r);
    }
    if (!e->json.empty()) {
      nlohmann::json j;
      j["frames_mapped"] = e->mesh.empty() ? r.stats.size() : cloud_frames.size();
      if (!e->mesh.empty()) j["mesh"] = e->mesh;
      j["holdout"] = e->holdout;
      if (!e->render_frames.empty()) j["frames"] = e->render_frames;
      else j["every"] = k;
      j["median_map_ms"] = median_ms(r.stats);
      j["size"] = {{"mesh_vertices", size.mesh_vertices},     {"mesh_triangles", size.mesh_triangles},
                   {"mesh_geometry_bytes", size.mesh_geometry_bytes}, {"mesh_texture_bytes", size.mesh_texture_bytes},
                   {"cloud_points", size.cloud_points},       {"cloud_bytes", size.cloud_bytes},
                   {"voxels", size.voxels},                   {"voxel_m", size.voxel_m},
                   {"points_per_vertex", size.points_per_vertex()}};
      j["shape"] = {{"faces", shape.faces},
                    {"min_angle_bin_edges_deg", MeshShapeReport::kBinEdgesDeg},
                    {"min_angle_faces", shape.min_angle_faces},
                    {"faces_under_10_deg", shape.slivers},
                    {"share_under_10_deg", shape.sliver_share()},
                    {"border_faces_under_10_deg", shape.border_slivers}};
      j["fidelity"] = {{"views", fid.views.size()},          {"median_coverage", fid.median_coverage},
                       {"pooled_coverage", fid.pooled_coverage}, {"median_psnr_db", fid.median_psnr_db},
                       {"median_ssim", fid.median_ssim},     {"median_depth_err_cm", fid.median_depth_err_cm}};
      const auto kinds_json = [](const UncoveredBreakdown& u) {
        nlohmann::json k;
        for (size_t i = 0; i < u.by_kind.size(); ++i) k[uncovered_kind_name(static_cast<UncoveredKind>(i))] = u.by_kind[i];
        return nlohmann::json{{"valid_px", u.valid}, {"uncovered_px", u.uncovered}, {"by_kind_px", k},
                              {"in_small_regions_px", u.in_small_regions}};
      };
      const auto split_json = [](const ErrorSplit& es) {
        nlohmann::json z;
        for (size_t i = 0; i < es.pixels.size(); ++i) {
          const ErrorZone zone = static_cast<ErrorZone>(i);
          const double p = es.psnr_db(zone);
          z[error_zone_name(zone)] = {{"pixels", es.pixels[i]},
                                      {"error_share", es.error_share(zone)},
                                      {"psnr_db", std::isfinite(p) ? nlohmann::json(p) : nlohmann::json(nullptr)}};
        }
        return z;
      };
      j["fidelity"]["uncovered"] = kinds_json(fid.uncovered);
      j["fidelity"]["error_by_zone"] = split_json(fid.error_split);
      nlohmann::json per = nlohmann::json::array();
      // NaN (a view the mesh does not cover) is written as null.
      const auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
      for (const auto& v : fid.views)
        per.push_back({{"frame", v.frame},
                       {"stamp", v.stamp_s},
                       {"valid_depth_px", v.valid_depth},
                       {"covered_px", v.covered_valid},
                       {"coverage", v.coverage},
                       {"psnr_db", num(v.psnr_db)},
                       {"ssim", num(v.ssim)},
                       {"median_depth_err_cm", num(v.median_depth_err_cm)},
                       {"mean_depth_err_cm", num(v.mean_depth_err_cm)},
                       {"p90_depth_err_cm", num(v.p90_depth_err_cm)},
                       {"uncovered", kinds_json(v.uncovered)}});
      j["fidelity"]["per_view"] = per;
      write_file_atomic(e->json, j.dump(2) + "\n");
    }
  });
});

}  // namespace
}  // namespace seamesh::cli
