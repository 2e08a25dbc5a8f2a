// `seamesh render`: the textured mesh of a map seen from any camera pose,
// written as a small RGB-D dataset (rgb/, 16-bit depth/, poses.tum), with
// the software renderer of `eval map` (render/rasterizer.h), headless.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <set>

#include "command.h"
#include "dataset_args.h"
#include "interrupt.h"
#include "seamesh/core/atomic_file.h"
#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/core/settings.h"
#include "seamesh/core/staging_folder.h"
#include "seamesh/eval/ate.h"
#include "seamesh/io/dataset.h"
#include "seamesh/io/depth_image.h"
#include "seamesh/io/trajectory_io.h"
#include "seamesh/mapping/mesh_readers.h"
#include "seamesh/pipeline/settings_reference.h"
#include "seamesh/render/marker_ocr.h"
#include "seamesh/render/rasterizer.h"
#include "seamesh/render/view_poses.h"

namespace fs = std::filesystem;

namespace seamesh::cli {
namespace {

struct RenderArgs {
  std::string input, poses, pose, from, at, up, markers, seen_by, map_trajectory, settings, out;
  bool overwrite = false;
  std::vector<std::string> overrides;
  double distance_m = 1.2, seen_range_m = 5.0, seen_angle_deg = 60.0, headlight = 0.0;
};

// The mesh file of INPUT: the file itself, or a `seamesh run` / `map`
// folder's textured mesh.obj (mesh.ply, vertex colours, when it has none).
std::string mesh_path_of(const std::string& input) {
  if (!fs::exists(input)) throw IoError(fmt::format("{}: no such mesh file or output folder", input));
  if (!fs::is_directory(input)) {
    std::string ext = fs::path(input).extension().string();
    for (char& c : ext) c = (char)std::tolower((unsigned char)c);
    if (ext == ".glb")
      throw IoError(fmt::format("{}: GLB is not read back; give the output folder or its mesh.obj (the same "
                                "textured mesh)", input));
    return input;
  }
  for (const char* name : {"mesh.obj", "mesh.ply"}) {
    const fs::path p = fs::path(input) / name;
    if (fs::exists(p)) return p.string();
  }
  throw IoError(fmt::format("{}: folder holds neither mesh.obj nor mesh.ply (is it a `seamesh run` or `seamesh map` "
                            "output?)", input));
}

struct View {
  double stamp_s = 0;
  Pose T_world_cam;
};


void run_render(const RenderArgs& a) {
  const StopOnSignal stop;  // Ctrl-C: stop at the next view, nothing written
  // Everything is read and checked before anything is written.
  Settings s = Settings::load(a.settings);
  for (const auto& kv : a.overrides) apply_set_override(s, kv);
  check_all_settings(Settings(s));  // every key in range, as the other commands check them
  if (!has_camera(s))
    throw SettingsError(fmt::format("{}: no camera (Camera.fx/fy/cx/cy/width/height): `seamesh render` takes the "
                                    "image size and intrinsics from it", a.settings));
  const PinholeCamera camera = read_camera(s);
  double factor = read_dataset_options(s).depth_factor;
  if (factor == 0) {
    factor = 5000.0;
    spdlog::info("DepthMapFactor not given: depth PNGs use the TUM scale, 5000 per metre");
  }
  report_unused_keys(s, "render");

  std::vector<View> views;
  std::vector<MarkerFace> markers;
  const int modes = !a.poses.empty() + !a.pose.empty() + !a.from.empty() + !a.markers.empty();
  if (modes != 1) throw Error("give exactly one of --poses FILE, --pose \"tx ty tz qx qy qz qw\", --from/--look-at, --markers FILE");
  if (!a.from.empty() != !a.at.empty()) throw Error("--from and --look-at go together");
  if (!a.up.empty() && a.from.empty()) throw Error("--up goes with --from/--look-at");
  if (!a.seen_by.empty() && a.markers.empty()) throw Error("--seen-by goes with --markers");
  if (!a.map_trajectory.empty() && a.seen_by.empty()) throw Error("--map-trajectory needs --seen-by (the ground truth)");
  if (!a.poses.empty()) {
    for (const auto& p : read_tum(a.poses)) views.push_back({p.stamp_s, p.T_world_cam});
    if (views.empty()) throw IoError(a.poses + ": no poses");
  } else if (!a.pose.empty()) {
    views.push_back({0.0, parse_pose_text(a.pose, "--pose")});
  } else if (!a.from.empty()) {
    std::optional<Eigen::Vector3d> up;
    if (!a.up.empty()) up = parse_point_text(a.up, "--up");
    views.push_back({0.0, look_at_pose(parse_point_text(a.from, "--from"), parse_point_text(a.at, "--look-at"), up)});
  } else {
    markers = read_markers_csv(a.markers);
    if (markers.empty()) throw IoError(a.markers + ": no markers");
    for (size_t i = 0; i < markers.size(); ++i) views.push_back({(double)i, frontal_marker_pose(markers[i], a.distance_m)});
  }
  // A map in its own frame (`seamesh run`: the first camera's): the marker
  // views are moved into it by the rigid alignment of its trajectory to the
  // ground truth (map ~ S^-1 gt).
  std::vector<Pose> frontal_in_markers_frame;
  for (const View& v : views) frontal_in_markers_frame.push_back(v.T_world_cam);
  if (!a.map_trajectory.empty()) {
    AteOptions ao;
    ao.align = Alignment::kSe3;
    ao.max_dt_s = 0.02;
    const AteResult ate = compute_ate(read_trajectory(a.map_trajectory), read_trajectory(a.seen_by), ao);
    Pose S = Pose::Identity();
    S.linear() = ate.alignment.R;
    S.translation() = ate.alignment.t;
    for (View& v : views) v.T_world_cam = S.inverse() * v.T_world_cam;
    spdlog::info("marker views moved into the frame of {}: SE(3) alignment to {}, ATE rmse {:.3f} m over {} poses",
                 a.map_trajectory, a.seen_by, ate.stats.rmse, ate.matched);
  }
  // Which markers the dive saw: the whole face in some frame of --seen-by.
  std::vector<size_t> seen_frames(markers.size(), 0);
  if (!a.seen_by.empty()) {
    const Trajectory dive = read_trajectory(a.seen_by);
    for (size_t m = 0; m < markers.size(); ++m)
      for (const auto& p : dive)
        seen_frames[m] += marker_in_view(markers[m], camera, p.T_world_cam, a.seen_range_m, a.seen_angle_deg);
  }
  check_out_folder(a.out, a.overwrite, a.input);  // never the folder that holds the mesh
  const std::string mesh_file = mesh_path_of(a.input);
  spdlog::info("mesh: {}", mesh_file);
  const TexturedMesh mesh = read_mesh(mesh_file);
  if (mesh.faces.empty()) throw IoError(fmt::format("{}: the mesh has no faces", mesh_file));
  spdlog::info("{}: {} vertices, {} triangles, {} atlas pages; camera {}", mesh_file, mesh.num_vertices(),
               mesh.num_faces(), mesh.pages.size(), camera.describe());
  RenderOptions ro;
  ro.headlight = a.headlight;
  const MeshRenderer renderer(mesh, ro);

  // Written into a hidden folder beside --out, then moved into place: an
  // interrupted or failed render leaves --out as it was.
  const std::string out = fs::path(a.out).lexically_normal().string();
  StagingFolder staging(out);
  const std::string& stage = staging.path();
  ensure_directory(stage + "/rgb");
  ensure_directory(stage + "/depth");
  if (!markers.empty()) ensure_directory(stage + "/ocr");
  std::string rgb_txt = "# color images\n# file: 'seamesh render'\n# timestamp filename\n";
  std::string depth_txt = "# depth maps\n# file: 'seamesh render'\n# timestamp filename\n";
  std::string assoc;
  Trajectory echoed;
  size_t overflow = 0, empty_views = 0;
  for (size_t i = 0; i < views.size(); ++i) {
    throw_if_stopped("render");
    const RenderResult r = renderer.render(camera, views[i].T_world_cam);
    const std::string name = fmt::format("{:06d}.png", i);
    const std::string stamp = fmt::format("{:.6f}", views[i].stamp_s);
    write_png(stage + "/rgb/" + name, r.color);
    write_png(stage + "/depth/" + name, depth_to_u16(r.depth_m, factor, &overflow));
    if (cv::countNonZero(r.mask) == 0) ++empty_views;
    if (!markers.empty()) {
      // The face is where the frontal view in the markers' frame puts it.
      const cv::Rect face = marker_face_rect(markers[i], camera, frontal_in_markers_frame[i]);
      if (face.area() > 0) write_png(stage + "/ocr/" + name, marker_text_for_ocr(r.color(face)));
    }
    rgb_txt += fmt::format("{} rgb/{}\n", stamp, name);
    depth_txt += fmt::format("{} depth/{}\n", stamp, name);
    assoc += fmt::format("{} rgb/{} {} depth/{}\n", stamp, name, stamp, name);
    echoed.push_back({views[i].stamp_s, views[i].T_world_cam});
    if ((i + 1) % 100 == 0) spdlog::info("rendered {}/{}", i + 1, views.size());
  }
  write_tum(stage + "/poses.tum", echoed);
  write_file_atomic(stage + "/rgb.txt", rgb_txt);
  write_file_atomic(stage + "/depth.txt", depth_txt);
  write_file_atomic(stage + "/associations.txt", assoc);
  s.write_effective(stage + "/settings.yaml");
  if (!markers.empty()) {
    std::string csv = "index,kind,label,code,seen,frames_seen\n";
    for (size_t m = 0; m < markers.size(); ++m)
      csv += fmt::format("{},{},{},{},{},{}\n", m, markers[m].kind, markers[m].label, markers[m].code,
                         a.seen_by.empty() ? "" : (seen_frames[m] > 0 ? "1" : "0"),
                         a.seen_by.empty() ? "" : std::to_string(seen_frames[m]));
    write_file_atomic(stage + "/markers.csv", csv);
  }
  prepare_out_folder(out, a.overwrite, a.input);
  staging.commit();
  if (overflow > 0)
    spdlog::warn("{} pixels lie beyond the 16-bit depth range ({:.1f} m at DepthMapFactor {}): written as 0",
                 overflow, 65535.0 / factor, factor);
  if (empty_views > 0) spdlog::warn("{} of {} views see nothing of the mesh", empty_views, views.size());
  std::cout << fmt::format("seamesh render: {} views of {} ({}x{}) -> {}/rgb, {}/depth, {}/poses.tum\n", views.size(),
                           mesh_file, camera.width(), camera.height(), out, out, out);
  if (!a.seen_by.empty()) {
    size_t seen = 0;
    for (size_t f : seen_frames) seen += f > 0;
    std::cout << fmt::format("  markers          {} of {} seen by {} (whole face within {} m and {} deg)\n", seen,
                             markers.size(), a.seen_by, a.seen_range_m, a.seen_angle_deg);
  }
}

const Registrar kRegistrar(45, [](CLI::App& app) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* c = app.add_subcommand(
      "render", "Render a textured mesh at given camera poses to PNG colour and 16-bit depth (a small dataset)");
  c->add_option("MESH_OR_OUTPUT_DIR", a->input,
                "Mesh file (.obj textured, .ply vertex colours) or a `seamesh run`/`map` output folder (its mesh.obj)")
      ->required();
  c->add_option("--poses", a->poses, "Camera poses T_world_cam, TUM file: one image per pose");
  c->add_option("--pose", a->pose, "One camera pose T_world_cam: \"tx ty tz qx qy qz qw\"");
  c->add_option("--from", a->from, "Camera position \"x y z\" (with --look-at)");
  c->add_option("--look-at", a->at, "Point \"x y z\" the camera at --from looks at");
  c->add_option("--up", a->up,
                "With --from/--look-at: world direction \"x y z\" shown up (default +z, else -y when looking along z)");
  c->add_option("--markers", a->markers,
                "A `seamesh synth` markers.csv: one frontal view of each marker's labelled face (see --distance), and in "
                "OUT/ocr/ its text band binarised for a text recogniser");
  c->add_option("--distance", a->distance_m, "With --markers: camera distance to the face, m")->capture_default_str();
  c->add_option("--seen-by", a->seen_by,
                "With --markers: the dive's trajectory; OUT/markers.csv says which markers it saw (whole face in "
                "some frame, see --seen-range/--seen-angle)");
  c->add_option("--map-trajectory", a->map_trajectory,
                "With --seen-by: the map's own trajectory (e.g. a `seamesh run` folder's trajectory.tum) when the "
                "map is not in the markers' frame: the views are moved into it by SE(3) alignment to --seen-by");
  c->add_option("--seen-range", a->seen_range_m, "With --seen-by: farthest corner depth that counts as seen, m")
      ->capture_default_str();
  c->add_option("--seen-angle", a->seen_angle_deg,
                "With --seen-by: largest angle between the face normal and the direction to the camera, degrees")
      ->capture_default_str();
  c->add_option("--headlight", a->headlight, "Headlight shading in [0, 1] (0 keeps the texture's photometry)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  c->add_option("--settings", a->settings, "Settings file: Camera.* (image size, intrinsics) and DepthMapFactor")
      ->required()
      ->check(CLI::ExistingFile);
  c->add_option("--set", a->overrides, "Override a setting: KEY=VALUE (repeatable)");
  c->add_option("--out", a->out, "Output folder (an existing non-empty one is refused unless --overwrite)")->required();
  c->add_flag("--overwrite", a->overwrite, "Clear a non-empty --out first (without it, one is refused)");
  c->callback([a] { run_render(*a); });
});

}  // namespace
}  // namespace seamesh::cli
