// Writes a small but complete `seamesh run`-style output folder for the
// viewer's browser test and for trying `seamesh view` without running the
// pipeline: a textured relief wall two metres in front of the first camera
// (scene.glb, and scene_raw.glb with a water-tinted texture), the trajectory
// as a GLB line strip and as TUM files, ground truth, keyframes, summary.json,
// timings.csv, features.csv, a preview and report.html.
//
// usage: make_viewer_fixture OUT_DIR
//
// tinygltf lives in this one file (STYLE: heavy dependencies behind one .cc).
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "seamesh/core/atomic_file.h"
#include "seamesh/core/error.h"
#include "seamesh/core/pose.h"
#include "seamesh/report/report.h"
#include "seamesh/report/report_data_io.h"

namespace {

using seamesh::Trajectory;

constexpr int kGrid = 24;           // vertices per side of the relief
constexpr double kWallDepthM = 2.0; // distance of the wall from the first camera
constexpr int kPoses = 60;
constexpr double kRateHz = 10.0;

cv::Mat make_texture(bool raw) {
  cv::Mat tex(384, 512, CV_8UC3);
  for (int v = 0; v < tex.rows; ++v)
    for (int u = 0; u < tex.cols; ++u) {
      const bool check = ((u / 32) + (v / 32)) % 2 == 0;
      const double shade = 0.75 + 0.25 * std::sin(u * 0.05) * std::cos(v * 0.07);
      const cv::Vec3d sand(120, 170, 205), rock(70, 95, 110);  // BGR
      const cv::Vec3d c = (check ? sand : rock) * shade;
      tex.at<cv::Vec3b>(v, u) = cv::Vec3b(cv::saturate_cast<uchar>(c[0]), cv::saturate_cast<uchar>(c[1]),
                                          cv::saturate_cast<uchar>(c[2]));
    }
  cv::rectangle(tex, {96, 120}, {416, 264}, {235, 235, 235}, cv::FILLED);
  cv::putText(tex, "SEAMESH 42", {112, 210}, cv::FONT_HERSHEY_SIMPLEX, 1.6, {20, 20, 160}, 4, cv::LINE_AA);
  if (raw) {
    // What the camera saw before enhancement: red absorbed, blue-green haze.
    cv::Mat f;
    tex.convertTo(f, CV_32FC3);
    std::vector<cv::Mat> ch;
    cv::split(f, ch);
    ch[0] = ch[0] * 0.6 + 70;  // B
    ch[1] = ch[1] * 0.55 + 60; // G
    ch[2] = ch[2] * 0.2 + 10;  // R
    cv::merge(ch, f);
    f.convertTo(tex, CV_8UC3);
  }
  return tex;
}

Trajectory make_trajectory(double phase) {
  Trajectory traj;
  for (int i = 0; i < kPoses; ++i) {
    const double s = static_cast<double>(i) / (kPoses - 1);
    seamesh::StampedPose p;
    p.stamp_s = 1000.0 + i / kRateHz;
    const Eigen::Vector3d t(-0.5 + s + 0.01 * std::sin(7 * s + phase), 0.05 * std::sin(3 * s + phase),
                            0.2 * s + 0.01 * phase);
    const double yaw = -0.25 * (s - 0.5), pitch = 0.05 * std::sin(4 * s);
    const Eigen::Quaterniond q = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX());
    p.T_world_cam = seamesh::make_pose(t, q);
    traj.push_back(p);
  }
  return traj;
}

std::string tum_text(const Trajectory& traj, int every) {
  std::string out;
  char buf[256];
  for (size_t i = 0; i < traj.size(); i += every) {
    const auto v = seamesh::pose_to_tum(traj[i].T_world_cam);
    std::snprintf(buf, sizeof(buf), "%.6f %.6f %.6f %.6f %.6f %.6f %.6f %.6f\n", traj[i].stamp_s, v[0], v[1], v[2],
                  v[3], v[4], v[5], v[6]);
    out += buf;
  }
  return out;
}

// Appends bytes to buffer 0 as a new buffer view (4-byte aligned); returns its index.
int add_view(tinygltf::Model& m, const void* data, size_t size, int target) {
  auto& buf = m.buffers[0].data;
  while (buf.size() % 4) buf.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = buf.size();
  view.byteLength = size;
  if (target) view.target = target;
  buf.insert(buf.end(), static_cast<const unsigned char*>(data), static_cast<const unsigned char*>(data) + size);
  m.bufferViews.push_back(view);
  return static_cast<int>(m.bufferViews.size()) - 1;
}

int add_accessor(tinygltf::Model& m, int view, int component, int type, size_t count, std::vector<double> mn = {},
                 std::vector<double> mx = {}) {
  tinygltf::Accessor a;
  a.bufferView = view;
  a.componentType = component;
  a.type = type;
  a.count = count;
  a.minValues = std::move(mn);
  a.maxValues = std::move(mx);
  m.accessors.push_back(a);
  return static_cast<int>(m.accessors.size()) - 1;
}

std::string make_glb(const cv::Mat& texture_bgr, const Trajectory& traj) {
  tinygltf::Model m;
  m.asset.version = "2.0";
  m.asset.generator = "seamesh make_viewer_fixture";
  m.buffers.resize(1);

  std::vector<float> pos, uv;
  std::vector<uint32_t> idx;
  std::vector<double> mn(3, 1e9), mx(3, -1e9);
  for (int j = 0; j < kGrid; ++j)
    for (int i = 0; i < kGrid; ++i) {
      const double u = static_cast<double>(i) / (kGrid - 1), v = static_cast<double>(j) / (kGrid - 1);
      const double x = -1.2 + 2.4 * u, y = -0.9 + 1.8 * v;  // world: x right, y down
      const double z = kWallDepthM + 0.15 * std::sin(3 * x) * std::cos(2 * y);
      const double p[3] = {x, y, z};
      for (int k = 0; k < 3; ++k) {
        pos.push_back(static_cast<float>(p[k]));
        mn[k] = std::min(mn[k], static_cast<double>(static_cast<float>(p[k])));
        mx[k] = std::max(mx[k], static_cast<double>(static_cast<float>(p[k])));
      }
      uv.push_back(static_cast<float>(u));
      uv.push_back(static_cast<float>(v));
    }
  for (int j = 0; j + 1 < kGrid; ++j)
    for (int i = 0; i + 1 < kGrid; ++i) {
      const uint32_t a = j * kGrid + i, b = a + 1, c = a + kGrid, d = c + 1;
      // Counter-clockwise seen from the camera at the origin (normal towards -z).
      for (uint32_t k : {a, c, b, b, c, d}) idx.push_back(k);
    }
  const int acc_pos = add_accessor(m, add_view(m, pos.data(), pos.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                                   TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, pos.size() / 3, mn, mx);
  const int acc_uv = add_accessor(m, add_view(m, uv.data(), uv.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                                  TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, uv.size() / 2);
  const int acc_idx = add_accessor(m, add_view(m, idx.data(), idx.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                                   TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, idx.size());

  std::vector<uchar> png;
  cv::imencode(".png", texture_bgr, png);
  tinygltf::Image image;
  image.mimeType = "image/png";
  image.bufferView = add_view(m, png.data(), png.size(), 0);
  m.images.push_back(image);
  tinygltf::Sampler sampler;
  sampler.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
  sampler.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
  sampler.wrapS = sampler.wrapT = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
  m.samplers.push_back(sampler);
  tinygltf::Texture tex;
  tex.source = 0;
  tex.sampler = 0;
  m.textures.push_back(tex);

  tinygltf::Material mesh_mat;
  mesh_mat.name = "atlas";
  mesh_mat.pbrMetallicRoughness.baseColorTexture.index = 0;
  mesh_mat.pbrMetallicRoughness.metallicFactor = 0.0;
  mesh_mat.doubleSided = true;
  m.materials.push_back(mesh_mat);
  tinygltf::Material line_mat;
  line_mat.name = "trajectory";
  line_mat.pbrMetallicRoughness.baseColorFactor = {1.0, 0.6, 0.1, 1.0};
  m.materials.push_back(line_mat);

  tinygltf::Primitive tri;
  tri.attributes["POSITION"] = acc_pos;
  tri.attributes["TEXCOORD_0"] = acc_uv;
  tri.indices = acc_idx;
  tri.material = 0;
  tri.mode = TINYGLTF_MODE_TRIANGLES;
  tinygltf::Mesh mesh;
  mesh.name = "map";
  mesh.primitives.push_back(tri);
  m.meshes.push_back(mesh);

  std::vector<float> line;
  for (const auto& p : traj)
    for (int k = 0; k < 3; ++k) line.push_back(static_cast<float>(p.T_world_cam.translation()[k]));
  tinygltf::Primitive strip;
  strip.attributes["POSITION"] = add_accessor(m, add_view(m, line.data(), line.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                                              TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, line.size() / 3);
  strip.material = 1;
  strip.mode = TINYGLTF_MODE_LINE_STRIP;
  tinygltf::Mesh traj_mesh;
  traj_mesh.name = "trajectory";
  traj_mesh.primitives.push_back(strip);
  m.meshes.push_back(traj_mesh);

  tinygltf::Node root, map_node, traj_node;
  root.name = "world";
  // World frame (x right, y down, z forward) to glTF Y-up: rotate 180 degrees about x.
  root.matrix = {1, 0, 0, 0, 0, -1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1};
  root.children = {1, 2};
  map_node.mesh = 0;
  traj_node.mesh = 1;
  m.nodes = {root, map_node, traj_node};
  tinygltf::Scene scene;
  scene.nodes = {0};
  m.scenes.push_back(scene);
  m.defaultScene = 0;

  std::ostringstream out;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&m, out, false, true)) throw seamesh::Error("tinygltf could not write the GLB");
  return out.str();
}

// One entry of summary.json's loop_closing.closures between frames `frame` and `matched`.
std::string closure_json(const char* kind, int frame, int matched, const Trajectory& est) {
  auto pos = [&](int i) {
    const Eigen::Vector3d t = est[i].T_world_cam.translation();
    char buf[96];
    std::snprintf(buf, sizeof(buf), "[%.6f, %.6f, %.6f]", t.x(), t.y(), t.z());
    return std::string(buf);
  };
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "{\"kind\": \"%s\", \"frame\": %d, \"stamp\": %.6f, \"keyframe\": %d, \"matched_keyframe\": %d, "
                "\"matched_frame\": %d, \"inliers\": 150, \"correction_m\": 0.2, \"correction_deg\": 1.5, "
                "\"time_ms\": 30.0, \"global_ba_ms\": 200.0, \"query_position\": %s, \"match_position\": %s}",
                kind, frame, est[frame].stamp_s, frame / 10, matched / 10, matched, pos(frame).c_str(),
                pos(matched).c_str());
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: make_viewer_fixture OUT_DIR\n";
    return 2;
  }
  try {
    const std::string dir = argv[1];
    seamesh::ensure_directory(dir + "/previews");
    const Trajectory est = make_trajectory(0.0), gt = make_trajectory(0.6);
    const cv::Mat enhanced = make_texture(false), raw = make_texture(true);
    seamesh::write_file_atomic(dir + "/scene.glb", make_glb(enhanced, est));
    seamesh::write_file_atomic(dir + "/scene_raw.glb", make_glb(raw, est));
    seamesh::write_file_atomic(dir + "/trajectory.tum", tum_text(est, 1));
    seamesh::write_file_atomic(dir + "/keyframes.tum", tum_text(est, 10));
    seamesh::write_file_atomic(dir + "/groundtruth_aligned.tum", tum_text(gt, 1));
    // As tracked, before loop corrections: the estimate drifting away with time.
    Trajectory online = est;
    for (size_t i = 0; i < online.size(); ++i) online[i].T_world_cam.translation().y() += 0.004 * static_cast<double>(i);
    seamesh::write_file_atomic(dir + "/trajectory_online.tum", tum_text(online, 1));
    seamesh::write_file_atomic(
        dir + "/summary.json",
        "{\"dataset\": \"synthetic fixture (make_viewer_fixture)\", \"enhance\": \"physical\",\n"
        " \"camera\": {\"width\": 640, \"height\": 480, \"fx\": 525.0, \"fy\": 525.0, \"cx\": 319.5, \"cy\": 239.5},\n"
        " \"frames\": " + std::to_string(kPoses) + ", \"keyframes\": 6,\n"
        " \"ate\": {\"rmse\": 0.0123, \"mean\": 0.011, \"median\": 0.0105, \"std\": 0.004, \"min\": 0.001, "
        "\"max\": 0.02, \"matched\": " + std::to_string(kPoses) + "},\n"
        " \"map_size\": {\"mesh_vertices\": " + std::to_string(kGrid * kGrid) + ", \"mesh_triangles\": " +
        std::to_string(2 * (kGrid - 1) * (kGrid - 1)) + ", \"point_cloud_points\": 18432000, \"voxels_1cm\": 43200},\n"
        " \"loop_closing\": {\"enabled\": true, \"loops\": 1, \"merges\": 1, \"closures\": [" +
        closure_json("loop", kPoses - 1, 2, est) + ", " + closure_json("merge", 40, 12, est) + "]}}\n");
    std::string csv = "frame,stamp,enhance_ms,track_ms,map_ms,total_ms\n";
    std::string features = "frame,gftt_raw,gftt_enhanced,orb_raw,orb_enhanced\n";
    for (int i = 0; i < kPoses; ++i) {
      const double enh = 3.0 + (i % 5), trk = 15.0 + (i % 7), map = i % 10 == 0 ? 20.0 : 8.0;
      char row[160];
      std::snprintf(row, sizeof(row), "%d,%.6f,%.3f,%.3f,%.3f,%.3f\n", i, est[i].stamp_s, enh, trk, map, enh + trk + map);
      csv += row;
      std::snprintf(row, sizeof(row), "%d,%d,%d,%d,%d\n", i, 120 + (i * 7) % 40, 380 + (i * 11) % 60, 600 + (i * 5) % 90,
                    950 + (i * 13) % 80);
      features += row;
    }
    seamesh::write_file_atomic(dir + "/timings.csv", csv);
    seamesh::write_file_atomic(dir + "/features.csv", features);
    seamesh::write_file_atomic(dir + "/settings.yaml", "%YAML:1.0\n# make_viewer_fixture: no pipeline settings\n");
    if (!cv::imwrite(dir + "/previews/texture.png", enhanced)) throw seamesh::IoError("cannot write " + dir + "/previews/texture.png");
    // The report is made from the files above, as `seamesh run` would.
    seamesh::ReportData report = seamesh::read_report_data(dir);
    report.title = "seamesh viewer fixture";
    seamesh::write_report_html(dir + "/report.html", report);
    std::cout << "viewer fixture written to " << dir << "\n";
  } catch (const std::exception& e) {
    std::cerr << "make_viewer_fixture: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
