#include "seamesh/mapping/mesh_mapper.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <deque>
#include <limits>
#include <tuple>
#include <unordered_map>
#include <unordered_set>

#include "seamesh/core/error.h"
#include "seamesh/core/timer.h"
#include "seamesh/mapping/delaunay.h"
#include "seamesh/mapping/exposure.h"
#include "seamesh/mapping/final_face_index.h"
#include "seamesh/mapping/point_sampler.h"
#include "seamesh/mapping/pose_refiner.h"
#include "seamesh/mapping/surface_merge.h"
#include "seamesh/mapping/texture_scheduler.h"
#include "seamesh/mapping/triangle_filter.h"
#include "seamesh/core/rolling_shutter.h"

namespace seamesh {

std::string mapping_csv_header() {
  return "frame,stamp,time_ms,sampled,kept,rejected_2d,rejected_edge_3d,rejected_angle,vertices,triangles,"
         "rejected_depth,rejected_plane,rejected_overlap,new_points,window_vertices,window_triangles,cpu_ms,revisited,"
         "refine_points,refine_mm,refine_deg,filled,rejected_sliver";
}

std::string mapping_csv_row(const MappingFrameStats& s) {
  return fmt::format("{},{:.6f},{:.3f},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.3f},{},{},{:.2f},{:.3f},{},{}", s.frame,
                     s.stamp, s.time_ms, s.sampled, s.kept, s.rejected_2d, s.rejected_edge_3d, s.rejected_angle,
                     s.vertices, s.triangles, s.rejected_depth, s.rejected_plane, s.rejected_overlap, s.new_points,
                     s.window_vertices, s.window_triangles, s.cpu_ms, s.revisited, s.refine_points, s.refine_mm,
                     s.refine_deg, s.filled, s.rejected_sliver);
}

namespace {

struct Vertex {
  Eigen::Vector3d p_anchor;  // in the anchor keyframe's camera frame
  Eigen::Vector3d p_world;   // cached T_world_anchor * p_anchor
  int anchor = -1;
  int observations = 1;  // depth observations averaged into the position (MappingOptions::fuse_observations)
  std::array<uint8_t, 3> rgb_enhanced{0, 0, 0};
  std::array<uint8_t, 3> rgb_raw{0, 0, 0};
  // Scratch of the current frame: which frame last listed it, and where.
  int mark = -1;
  int local = -1;
};

// A face's geometry and window state; its texture is in the TextureScheduler
// under the same id.
struct Face {
  Eigen::Vector3i v;
  int created_seq = -1;
  int last_seen_seq = -1;  // the face is in the window while seen in the last N frames
  bool in_window = false;
  bool removed = false;  // merged away (merge_duplicate_surfaces): in no list but its anchors'
};

struct LocalVertex {
  int id = -1;
  // Geometry: in the camera at the depth image's time.
  Eigen::Vector3d p_cam;
  Eigen::Vector2d px_undist, px_raw;
  // Texture: in the camera at the colour image's time (the same as above
  // when the frame has no separate depth pose).
  Eigen::Vector3d p_cam_tex;
  Eigen::Vector2d px_tex_undist;
  bool front = false;    // in front of the camera and not hidden behind the measured depth
  bool in_image = false; // front, and its raw projection inside the image
  bool visible = false;  // front, and within min_dist_to_projected_px of the image: joins the triangulation
  bool in_view = false;  // front, and inside the colour image by view_border_px (texture candidate)
  bool made_now = false; // a vertex this frame made (close_holes sees it; depth fusion skips it)
};

void check_image(const cv::Mat& m, int type, const PinholeCamera& cam, const char* what, int frame) {
  if (m.empty()) throw Error(fmt::format("mapping: frame {}: the {} image is empty", frame, what));
  if (m.type() != type)
    throw Error(fmt::format("mapping: frame {}: the {} image has the wrong type", frame, what));
  if (m.cols != cam.width() || m.rows != cam.height())
    throw Error(fmt::format("mapping: frame {}: the {} image is {}x{} but the camera is {}x{}", frame, what, m.cols,
                            m.rows, cam.width(), cam.height()));
}

bool finite_pose(const Pose& T) { return T.matrix().allFinite(); }

// Barycentric weights of a triangle's centroid and three inner points: where
// the overlap test (eq. 4) and the depth test of a closing face look.
const std::vector<std::array<double, 3>> kInnerPoints = {
    {1 / 3.0, 1 / 3.0, 1 / 3.0}, {0.6, 0.2, 0.2}, {0.2, 0.6, 0.2}, {0.2, 0.2, 0.6}};

// A finer pattern (the inner points of a 6-step barycentric grid): the
// overlap test of a closing face, and the depth test of a long one.
const std::vector<std::array<double, 3>> kHoleW = {
    {2 / 6.0, 2 / 6.0, 2 / 6.0}, {4 / 6.0, 1 / 6.0, 1 / 6.0}, {1 / 6.0, 4 / 6.0, 1 / 6.0},
    {1 / 6.0, 1 / 6.0, 4 / 6.0}, {3 / 6.0, 2 / 6.0, 1 / 6.0}, {3 / 6.0, 1 / 6.0, 2 / 6.0},
    {2 / 6.0, 3 / 6.0, 1 / 6.0}, {1 / 6.0, 3 / 6.0, 2 / 6.0}, {2 / 6.0, 1 / 6.0, 3 / 6.0},
    {1 / 6.0, 2 / 6.0, 3 / 6.0}};

std::array<uint8_t, 3> rgb_at(const cv::Mat& bgr, const Eigen::Vector2d& px) {
  const int x = std::clamp(static_cast<int>(std::lround(px.x())), 0, bgr.cols - 1);
  const int y = std::clamp(static_cast<int>(std::lround(px.y())), 0, bgr.rows - 1);
  const cv::Vec3b c = bgr.at<cv::Vec3b>(y, x);
  return {c[2], c[1], c[0]};
}

std::array<uint8_t, 3> scaled(const std::array<uint8_t, 3>& c, double gain) {
  if (gain == 1.0) return c;
  std::array<uint8_t, 3> out;
  for (int k = 0; k < 3; ++k) out[k] = static_cast<uint8_t>(std::clamp(c[k] * gain + 0.5, 0.0, 255.0));
  return out;
}

// A new corner with depth, a candidate vertex of this frame's triangles.
struct NewPoint {
  Eigen::Vector2d px_raw, px_undist;
  Eigen::Vector3d p_cam;
  int vertex = -1;  // global id once used by a kept face
};

// The Delaunay input of one frame: the visible window vertices first
// (tri_local: their index in the frame's local vertices), then the new points.
struct TriangulationInput {
  std::vector<int> tri_local;
  std::vector<Eigen::Vector2d> pts2d;
  std::vector<NewPoint> fresh;
};

}  // namespace

struct MeshMapper::Impl {
  PinholeCamera camera;
  MappingOptions opt;
  std::vector<Vertex> vertices;
  std::vector<Face> faces;
  struct Anchor {
    Pose T_world_anchor;
    std::vector<int> vertices;
    // Faces with a vertex anchored here (a face is listed by each of its
    // vertices' anchors): re-keyed in the index of final faces when the
    // anchor moves, and the faces a merge looks at.
    std::vector<int> faces;
  };
  std::unordered_map<int, Anchor> anchors;
  std::vector<int> window_faces;  // faces seen in the last N frames
  FinalFaceIndex final_faces;     // MappingOptions::revisit
  TextureScheduler texture;       // views, image store, bakes
  int next_seq = 0;
  size_t removed_faces = 0;  // merge_duplicate_surfaces
  // refine_poses: the last frame's correction of its given pose (world
  // frame, T_refined = correction * T_given), carried to the next frame.
  Pose correction = Pose::Identity();

  // Per-frame scratch, kept to avoid reallocations.
  std::vector<LocalVertex> local;
  std::vector<std::vector<int>> bins;
  int bins_nx = 0, bins_ny = 0;
  static constexpr double kBinPx = 16.0;
  static constexpr int kOverlapHits = 2;  // see overlaps_window_surface
  // Depth sample spacing of the revisit lookup, pixels.
  static constexpr int kRevisitStepPx = 16;
  // The revisit lookup's voxels: those of the samples and the ones within this many voxels of them.
  static constexpr int kRevisitRing = 1;
  std::vector<Eigen::Vector3d> revisit_points;  // scratch
  struct GridRay {
    int x, y;
    Eigen::Vector3d ray;
  };
  std::vector<GridRay> revisit_rays;
  // close_holes scratch.
  std::vector<uint64_t> edge_keys;
  std::vector<std::pair<int, int>> boundary_edges;
  std::vector<int> adj_start, adj, bfs_parent, bfs_depth, bfs_stamp, bfs_queue, bfs_cycle;
  // close_notches scratch.
  std::vector<int> notch_next, notch_prev, notch_bin_start, notch_bin_items;
  std::unordered_set<uint64_t> notch_edges;
  std::unordered_set<uint64_t> tried;

  // One frame as integrate() sees it once its poses are set.
  struct Frame {
    const MapperInput* in = nullptr;
    const cv::Mat* raw_img = nullptr;  // the raw image, or the enhanced one when there is none
    int seq = -1;
    // Geometry (depth) and texture (colour) may be seen at different times:
    // camd is the camera at the depth stamp, camc the camera at the colour
    // stamp, and T_color_depth = T_camc_world * T_world_camd maps points from
    // the first into the second.
    bool split = false;
    Pose T_world_camd, T_cam_world, T_camc_world, T_color_depth, T_anchor_world;
    // Rolling shutter: every row at its own pose (both images; rows are raw rows).
    RollingShutter rs;
    bool rs_on = false;
    double sharp = 1.0;  // the view score's sharpness factor
    double gain_enhanced = 1.0, gain_raw = 1.0;  // exposure of this frame's images
  };

  Impl(const PinholeCamera& c, const MappingOptions& o)
      : camera(c), opt(o), final_faces(o.revisit_cell_m), texture(c, o) {
    opt.check();
    bins_nx = static_cast<int>(std::ceil(c.width() / kBinPx)) + 2;
    bins_ny = static_cast<int>(std::ceil(c.height() / kBinPx)) + 2;
    bins.resize(static_cast<size_t>(bins_nx) * bins_ny);
    if (opt.revisit)  // the revisit lookup's sample grid: rays at unit depth, undistorted once
      for (int y = kRevisitStepPx / 2; y < c.height(); y += kRevisitStepPx)
        for (int x = kRevisitStepPx / 2; x < c.width(); x += kRevisitStepPx)
          revisit_rays.push_back({x, y, c.unproject(Eigen::Vector2d(x, y), 1.0)});
  }

  double view_resolution(const std::array<Eigen::Vector3d, 3>& p) const {
    const double zc = (p[0].z() + p[1].z() + p[2].z()) / 3.0;
    if (zc <= 0) return -1;
    return view_cosine(p) * camera.fx() / zc;
  }

  // A point in a camera at its pose time -> in the camera of the row that sees it.
  Eigen::Vector3d seen(const Frame& fr, const Eigen::Vector3d& p) const {
    const auto raw_row = [this](const Eigen::Vector3d& q) { return camera.project(q).y(); };
    return fr.rs_on ? to_row_camera(fr.rs, p, raw_row) : p;
  }

  Eigen::Vector3d centroid(const Face& f) const {
    return (vertices[f.v[0]].p_world + vertices[f.v[1]].p_world + vertices[f.v[2]].p_world) / 3.0;
  }

  // What the measured depth says of a final face the frame sees.
  enum class Revisit { kNo, kConfirmed, kCorrected };

  // Whether the measured depth confirms a final face the frame sees: every
  // vertex is in front of the camera, at least one projects into the image,
  // and each that does projects onto a depth within the sensor's noise (plus
  // the pose error: revisit_depth_*) of its own (the surface is still there,
  // and the poses agree with the ones that made it). With eq. 4's wider
  // d_min, faces a few cm off came back, kept new samples away and stayed.
  // A face across the image border counts: left out, the border strip was
  // meshed again over it (a second layer on every revisit).
  // With revisit_correct a vertex off by more than the noise but within
  // d_min is to be moved instead (kCorrected; `off` says which): meshing the
  // view again over such faces grew the map on every revisit.
  Revisit depth_confirms(const Face& f, const cv::Mat& depth_m, const Pose& T_cam_world,
                         std::array<bool, 3>& off) const {
    int inside = 0;
    off = {false, false, false};
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = T_cam_world * vertices[f.v[k]].p_world;
      if (p.z() <= 1e-6) return Revisit::kNo;
      const Eigen::Vector2d px = camera.project(p);
      const int x = static_cast<int>(std::lround(px.x())), y = static_cast<int>(std::lround(px.y()));
      if (x < 0 || y < 0 || x >= depth_m.cols || y >= depth_m.rows) continue;  // no depth to test against
      const float d = depth_m.at<float>(y, x);
      if (!(d > 0)) return Revisit::kNo;
      const double err = std::abs(p.z() - d);
      if (err > opt.revisit_depth_abs_m + opt.revisit_depth_quad * d * d) {
        if (!opt.revisit_correct || err > opt.d_min_m + opt.d_min_rel * d) return Revisit::kNo;
        off[k] = true;
      }
      ++inside;
    }
    if (inside == 0) return Revisit::kNo;
    return off[0] || off[1] || off[2] ? Revisit::kCorrected : Revisit::kConfirmed;
  }

  // Brings back into the window the final faces in and next to the voxels
  // that this frame's depth image sees (a sample every kRevisitStepPx; the
  // neighbours hold the faces whose centroid lies just outside the image or
  // between samples) and that its depth confirms (depth_confirms), each as
  // if last seen N frames ago: it stays while the frames see it and leaves
  // N frames after the last. A corrected face's off vertices take this
  // frame's depth (fuse_depth: a single raw pixel moved them across depth
  // edges) and its patch restarts at its next view. Returns how many came
  // back.
  int revisit_final_faces(const cv::Mat& depth_m, const Pose& T_world_camd, const Pose& T_cam_world, int seq) {
    if (final_faces.empty()) return 0;
    revisit_points.clear();
    for (const GridRay& r : revisit_rays) {
      const float d = depth_m.at<float>(r.y, r.x);
      if (!(d >= opt.min_depth_m && d <= opt.max_depth_m)) continue;
      revisit_points.push_back(T_world_camd * (r.ray * d));
    }
    int back = 0;
    std::array<bool, 3> off{};
    for (int id : final_faces.faces_in_cells_around(revisit_points, kRevisitRing)) {
      Face& f = faces[static_cast<size_t>(id)];
      if (f.in_window) continue;
      const Revisit r = depth_confirms(f, depth_m, T_cam_world, off);
      if (r == Revisit::kNo) continue;
      f.in_window = true;
      texture.set_revisit_rebake(id, true);
      if (r == Revisit::kCorrected) {
        // fuse_depth replaces each off vertex with this frame's robust depth.
        for (int k = 0; k < 3; ++k)
          if (off[k]) vertices[f.v[k]].observations = 0;
        texture.restart_at_next_view(id);
      }
      f.last_seen_seq = seq - opt.window_frames;
      window_faces.push_back(id);
      ++back;
    }
    return back;
  }

  int bin_x(double x) const { return std::clamp(static_cast<int>(std::floor(x / kBinPx)) + 1, 0, bins_nx - 1); }
  int bin_y(double y) const { return std::clamp(static_cast<int>(std::floor(y / kBinPx)) + 1, 0, bins_ny - 1); }

  // A new triangle that covers part of a visible window face in the image
  // and lies on that face's surface (within d_min) would duplicate it: the
  // Delaunay of old + new points can re-cut old faces near the mesh border.
  // Tested at the centroid and three inner points; it is a duplicate when
  // kOverlapHits of them lie on window faces. One hit rejected every
  // triangle that touched the old mesh, and the gaps along old faces stayed
  // open (cracks, which also pull SSIM down at their edges); with two, a
  // triangle that mostly fills a gap is kept (docs/results.md has the
  // figures of one against two).
  bool overlaps_window_surface(const std::array<Eigen::Vector2d, 3>& px, const std::array<Eigen::Vector3d, 3>& pc,
                               const std::vector<int>& visible_faces, int max_hits = kOverlapHits) const {
    return covers_window_surface(px, pc, visible_faces, kInnerPoints, max_hits);
  }

  // The same test at the points of barycentric weights `kW`: whether at
  // least max_hits of them lie on a face of `visible_faces` (in the image
  // and within d_min of its plane).
  bool covers_window_surface(const std::array<Eigen::Vector2d, 3>& px, const std::array<Eigen::Vector3d, 3>& pc,
                             const std::vector<int>& visible_faces, const std::vector<std::array<double, 3>>& kW,
                             int max_hits) const {
    int hits = 0;
    for (const auto& w : kW) {
      const Eigen::Vector2d q = w[0] * px[0] + w[1] * px[1] + w[2] * px[2];
      const Eigen::Vector3d p = w[0] * pc[0] + w[1] * pc[1] + w[2] * pc[2];
      const double dmin = opt.d_min_m + opt.d_min_rel * p.z();
      for (int id : bins[static_cast<size_t>(bin_y(q.y())) * bins_nx + bin_x(q.x())]) {
        const Face& face = faces[visible_faces[id]];
        const LocalVertex& a = local[vertices[face.v[0]].local];
        const LocalVertex& b = local[vertices[face.v[1]].local];
        const LocalVertex& c = local[vertices[face.v[2]].local];
        if (point_in_triangle(q, a.px_undist, b.px_undist, c.px_undist) &&
            point_plane_distance(a.p_cam, b.p_cam, c.p_cam, p) <= dmin) {
          if (++hits >= max_hits) return true;
          break;
        }
      }
    }
    return false;
  }

  // Whether the triangle of window vertices a, b, c is a visible window
  // face already (looked up in the bin of its centroid).
  bool is_visible_face(const LocalVertex& a, const LocalVertex& b, const LocalVertex& c,
                       const std::vector<int>& visible_faces) const {
    const Eigen::Vector2d q = (a.px_undist + b.px_undist + c.px_undist) / 3.0;
    for (int id : bins[static_cast<size_t>(bin_y(q.y())) * bins_nx + bin_x(q.x())]) {
      const Eigen::Vector3i& v = faces[visible_faces[id]].v;
      const auto has = [&v](int x) { return v[0] == x || v[1] == x || v[2] == x; };
      if (has(a.id) && has(b.id) && has(c.id)) return true;
    }
    return false;
  }


  // The colour scale that brings `img` to the map's exposure
  // (exposure_gain over the window vertices seen in it). Vertex colours are
  // themselves scaled so, which holds the map at the first frame's exposure.
  double frame_exposure_gain(const cv::Mat& img, std::array<uint8_t, 3> Vertex::*rgb) const {
    std::vector<ColourPair> pairs;
    pairs.reserve(local.size());
    for (const LocalVertex& lv : local)
      if (lv.in_image) pairs.push_back({vertices[lv.id].*rgb, rgb_at(img, lv.px_raw)});
    return exposure_gain(pairs);
  }

  void update_poses(const std::map<int, Pose>& poses) {
    for (const auto& [id, T] : poses)
      if (anchors.count(id) && !finite_pose(T))
        throw Error(fmt::format("mapping: update_poses: anchor {} has a non-finite pose", id));
    // All vertices first, then each touched face once: a face with vertices
    // of several moved anchors is re-keyed at its final centroid.
    std::vector<int> touched;
    for (const auto& [id, T] : poses) {
      auto it = anchors.find(id);
      if (it == anchors.end()) continue;
      // Unchanged (the pipeline passes every keyframe; local BA moves a
      // few): nothing to move, so the cost is that of the anchors that moved.
      if (it->second.T_world_anchor.matrix() == T.matrix()) continue;
      it->second.T_world_anchor = T;
      for (int v : it->second.vertices) vertices[v].p_world = T * vertices[v].p_anchor;
      if (opt.revisit) touched.insert(touched.end(), it->second.faces.begin(), it->second.faces.end());
    }
    if (touched.empty()) return;
    std::sort(touched.begin(), touched.end());
    touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
    for (int f : touched) final_faces.move(f, centroid(faces[static_cast<size_t>(f)]));
  }

  // The faces a merge looks at: those with a vertex of a moved anchor, and
  // the final and window faces in the voxels around them (the voxels a
  // copy within merge_distance_m of them can lie in).
  std::vector<int> merge_candidates(const std::vector<int>& moved) const {
    std::vector<int> out;
    if (moved.empty() || !opt.revisit) {
      for (size_t f = 0; f < faces.size(); ++f)
        if (!faces[f].removed) out.push_back(static_cast<int>(f));
      return out;
    }
    std::vector<Eigen::Vector3d> centroids;
    double extent = 0;  // the largest seed face, m
    for (int id : moved) {
      const auto it = anchors.find(id);
      if (it == anchors.end()) continue;
      for (int f : it->second.faces) {
        const Face& F = faces[static_cast<size_t>(f)];
        if (F.removed) continue;
        out.push_back(f);
        centroids.push_back(centroid(F));
        for (int k = 0; k < 3; ++k)
          extent = std::max(extent, (vertices[F.v[k]].p_world - vertices[F.v[(k + 1) % 3]].p_world).norm());
      }
    }
    if (out.empty()) return out;
    // A copy's centroid lies within a face's size plus the merge distance
    // (beyond 3 voxels the seeds' own neighbours cover it).
    const int ring = std::clamp(static_cast<int>(std::ceil((opt.merge_distance_m + extent) / opt.revisit_cell_m)), 1, 3);
    const std::vector<uint64_t> keys = final_faces.keys_around(centroids, ring);
    const std::vector<int> near = final_faces.faces_in_keys(keys);
    out.insert(out.end(), near.begin(), near.end());
    for (int f : window_faces)
      if (std::binary_search(keys.begin(), keys.end(), final_faces.cell_key(centroid(faces[static_cast<size_t>(f)]))))
        out.push_back(f);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

  SurfaceMergeStats merge_duplicate_surfaces(const std::vector<int>& moved) {
    Stopwatch watch;
    SurfaceMergeStats st;
    const std::vector<int> cand = merge_candidates(moved);
    st.faces_checked = static_cast<int>(cand.size());
    std::vector<MergeFace> in;
    in.reserve(cand.size());
    for (int f : cand) {
      const Face& F = faces[static_cast<size_t>(f)];
      MergeFace m;
      m.id = f;
      m.v = F.v;
      for (int k = 0; k < 3; ++k) m.p[k] = vertices[F.v[k]].p_world;
      m.created_seq = F.created_seq;
      m.texture_score = texture.texture_score(f);
      in.push_back(m);
    }
    SurfaceMergeOptions mo;
    mo.distance_m = opt.merge_distance_m;
    mo.max_angle_deg = opt.merge_max_angle_deg;
    mo.min_seq_gap = opt.window_frames;
    mo.keep_older = opt.merge_keep == "older";
    const SurfaceMergePlan plan = plan_surface_merge(in, mo);
    st.faces_duplicated = plan.duplicated;
    bool window_changed = false;
    for (int f : plan.remove) {
      Face& F = faces[static_cast<size_t>(f)];
      F.removed = true;
      window_changed = window_changed || F.in_window;
      F.in_window = false;
      final_faces.erase(f);
      texture.remove_face(f);
    }
    if (window_changed)
      window_faces.erase(std::remove_if(window_faces.begin(), window_faces.end(),
                                        [&](int f) { return faces[static_cast<size_t>(f)].removed; }),
                         window_faces.end());
    removed_faces += plan.remove.size();
    st.faces_removed = static_cast<int>(plan.remove.size());
    // The seam's faces stay in the window for a full window: the frames
    // after a loop closure see that place again.
    for (int f : plan.seam) {
      Face& F = faces[static_cast<size_t>(f)];
      if (!F.in_window) {
        F.in_window = true;
        window_faces.push_back(f);
      }
      F.last_seen_seq = std::max(F.last_seen_seq, next_seq - 1);
      texture.set_revisit_rebake(f, true);
    }
    st.faces_retextured = static_cast<int>(plan.seam.size());
    st.ms = watch.elapsed_ms();
    return st;
  }

  // The window's vertices with their surface normals (area-weighted face
  // normals, each turned towards the camera centre c_world): the model that
  // refine_poses aligns a frame to.
  std::vector<ModelPoint> window_model(const Eigen::Vector3d& c_world) {
    std::vector<ModelPoint> model;
    const int tag = -2 - next_seq;  // a mark no frame uses
    for (int f : window_faces) {
      const Face& F = faces[f];
      const Eigen::Vector3d& a = vertices[F.v[0]].p_world;
      Eigen::Vector3d n = (vertices[F.v[1]].p_world - a).cross(vertices[F.v[2]].p_world - a);
      if (n.dot(c_world - a) < 0) n = -n;
      for (int k = 0; k < 3; ++k) {
        Vertex& v = vertices[F.v[k]];
        if (v.mark != tag) {
          v.mark = tag;
          v.local = static_cast<int>(model.size());
          const auto& c = v.rgb_enhanced;
          model.push_back({v.p_world, Eigen::Vector3d::Zero(), 0.299f * c[0] + 0.587f * c[1] + 0.114f * c[2]});
        }
        model[v.local].n_world += n;
      }
    }
    for (ModelPoint& m : model) {
      const double len = m.n_world.norm();
      m.n_world = len > 0 ? Eigen::Vector3d(m.n_world / len) : Eigen::Vector3d::Zero();
    }
    return model;
  }


  // Refuses a frame whose images or poses cannot be mapped.
  void check_input(const MapperInput& input) const {
    check_image(input.color, CV_8UC3, camera, "colour", input.frame_index);
    check_image(input.depth_m, CV_32FC1, camera, "depth", input.frame_index);
    if (!input.color_raw.empty()) check_image(input.color_raw, CV_8UC3, camera, "raw colour", input.frame_index);
    if (!finite_pose(input.T_world_cam) || !finite_pose(input.T_world_anchor))
      throw Error(fmt::format("mapping: frame {}: non-finite pose", input.frame_index));
  }

  // Pose refinement (MappingOptions::refine_poses): the given pose,
  // corrected as the previous frame was, is aligned to the window. Returns
  // the input with the refined poses.
  MapperInput refine_pose(const MapperInput& input, const CornerImage& corners, MappingFrameStats* st) {
    MapperInput refined = input;
    // The depth image is aligned, at its own pose when it has one; the
    // colour pose takes the same correction.
    const Pose given_depth = input.T_world_cam_depth ? *input.T_world_cam_depth : input.T_world_cam;
    const Pose predicted = correction * given_depth;
    PoseRefineOptions ro;
    ro.sigma_t_m = opt.refine_sigma_t_m;
    ro.sigma_r_rad = opt.refine_sigma_r_deg * M_PI / 180.0;
    const PoseRefineResult rr =
        refine_pose_to_model(window_model(predicted.translation()), input.depth_m, camera, predicted, ro, corners.gray);
    correction = rr.T_world_cam * given_depth.inverse();
    refined.T_world_cam = correction * input.T_world_cam;
    if (input.T_world_cam_depth) refined.T_world_cam_depth = rr.T_world_cam;
    // With external poses each frame is its own anchor at its own pose.
    if (input.T_world_anchor.matrix() == input.T_world_cam.matrix()) refined.T_world_anchor = refined.T_world_cam;
    st->refine_points = rr.applied ? rr.points : 0;
    st->refine_mm = rr.applied ? 1000.0 * rr.correction_m : 0.0;
    st->refine_deg = rr.applied ? rr.correction_rad * 180.0 / M_PI : 0.0;
    return refined;
  }

  // The frame's anchor (the newest pose of a known keyframe wins and moves
  // its vertices), poses, rolling shutter and sequence number.
  Frame begin_frame(const MapperInput& in, double sharpness) {
    auto ait = anchors.find(in.anchor_id);
    if (ait == anchors.end()) {
      anchors[in.anchor_id].T_world_anchor = in.T_world_anchor;
    } else if (!ait->second.T_world_anchor.matrix().isApprox(in.T_world_anchor.matrix(), 1e-12)) {
      update_poses({{in.anchor_id, in.T_world_anchor}});
    }
    if (in.T_world_cam_depth && !finite_pose(*in.T_world_cam_depth))
      throw Error(fmt::format("mapping: frame {}: non-finite depth pose", in.frame_index));
    Frame fr;
    fr.in = &in;
    fr.raw_img = in.color_raw.empty() ? &in.color : &in.color_raw;
    fr.split = in.T_world_cam_depth.has_value();
    fr.T_world_camd = fr.split ? *in.T_world_cam_depth : in.T_world_cam;
    fr.T_cam_world = fr.T_world_camd.inverse();
    fr.T_camc_world = in.T_world_cam.inverse();
    fr.T_color_depth = fr.T_camc_world * fr.T_world_camd;
    fr.T_anchor_world = in.T_world_anchor.inverse();
    fr.seq = next_seq++;
    fr.rs.line_s = opt.rolling_shutter_line_s;
    fr.rs.mid_row = 0.5 * camera.height();
    fr.rs.height = camera.height();
    fr.rs.omega_cam_rad_s = in.omega_cam_rad_s;
    fr.rs.v_cam_m_s = in.v_cam_m_s;
    fr.rs_on = fr.rs.active();
    fr.sharp = opt.sharpness_weight > 0 ? std::pow(std::max(sharpness, 1e-3), opt.sharpness_weight) : 1.0;
    return fr;
  }

  // Step 1a: faces not seen for N frames leave the window: they are final
  // (their texture is baked when their best view's image leaves the store)
  // and, with revisits, indexed; the final faces this frame's depth
  // confirms come back. Returns how many came back.
  int update_window(const Frame& fr) {
    const int seq = fr.seq;
    window_faces.erase(std::remove_if(window_faces.begin(), window_faces.end(),
                                      [&](int f) {
                                        if (faces[f].last_seen_seq >= seq - opt.window_frames) return false;
                                        faces[f].in_window = false;
                                        texture.set_revisit_rebake(f, false);
                                        if (opt.revisit) final_faces.insert(f, centroid(faces[f]));
                                        return true;
                                      }),
                       window_faces.end());
    return opt.revisit ? revisit_final_faces(fr.in->depth_m, fr.T_world_camd, fr.T_cam_world, seq) : 0;
  }

  // Step 1b: projects the window's vertices into this frame (`local`):
  // where they fall, whether the measured depth hides them, and whether
  // they can give a texture view.
  void project_window(const Frame& fr) {
    const MapperInput& in = *fr.in;
    const int seq = fr.seq;
    const int W = camera.width(), H = camera.height();
    const double border = opt.view_border_px;
    const double reach = opt.min_dist_to_projected_px;
    local.clear();
    for (int f : window_faces)
      for (int k = 0; k < 3; ++k) {
        Vertex& v = vertices[faces[f].v[k]];
        if (v.mark == seq) continue;
        v.mark = seq;
        v.local = static_cast<int>(local.size());
        LocalVertex lv;
        lv.id = faces[f].v[k];
        lv.p_cam = fr.T_cam_world * v.p_world;
        const Eigen::Vector3d p_row = seen(fr, lv.p_cam);
        const double z = p_row.z();
        if (z > 1e-6 && lv.p_cam.z() > 1e-6) {
          lv.px_undist = camera.project_undistorted(p_row);
          lv.px_raw = camera.project(p_row);
          const double x = lv.px_raw.x(), y = lv.px_raw.y();
          if (x >= 0 && y >= 0 && x <= W - 1 && y <= H - 1) {
            const float d = in.depth_m.at<float>(static_cast<int>(std::lround(y)), static_cast<int>(std::lround(x)));
            const bool hidden = std::isfinite(d) && d > 0 && z > d + opt.occlusion_abs_m + opt.occlusion_rel * d;
            lv.front = lv.in_image = lv.visible = !hidden;
            lv.in_view = lv.visible;
          } else {
            // Outside the image there is no depth to test occlusion against.
            // Just outside, a vertex still blocks samples at the border and
            // joins the mesh there; further out it only bounds its faces.
            lv.front = true;
            lv.visible = x >= -reach && y >= -reach && x <= W - 1 + reach && y <= H - 1 + reach;
          }
          if (!fr.split) {
            lv.p_cam_tex = lv.p_cam;
            lv.px_tex_undist = lv.px_undist;
            lv.in_view = lv.in_view && x >= border && y >= border && x <= W - 1 - border && y <= H - 1 - border;
          } else if (lv.in_view) {
            lv.p_cam_tex = fr.T_camc_world * v.p_world;
            lv.in_view = false;
            const Eigen::Vector3d p_tex_row = seen(fr, lv.p_cam_tex);
            if (lv.p_cam_tex.z() > 1e-6 && p_tex_row.z() > 1e-6) {
              lv.px_tex_undist = camera.project_undistorted(p_tex_row);
              const Eigen::Vector2d r = camera.project(p_tex_row);
              lv.in_view = r.x() >= border && r.y() >= border && r.x() <= W - 1 - border && r.y() <= H - 1 - border;
            }
          }
        }
        local.push_back(lv);
      }
  }

  // Step 2: the visible window faces: each is seen again (stays in the
  // window), gives a texture view when it is whole in view, and is binned
  // for eq. 4. Returns them; the bins hold indices into it.
  std::vector<int> visible_window_faces(const Frame& fr) {
    for (auto& b : bins) b.clear();
    std::vector<int> visible_faces;
    for (int f : window_faces) {
      Face& face = faces[f];
      const LocalVertex& a = local[vertices[face.v[0]].local];
      const LocalVertex& b = local[vertices[face.v[1]].local];
      const LocalVertex& c = local[vertices[face.v[2]].local];
      // A face partly in view still covers what it covers (eq. 4), and stays in the window.
      if (!(a.front && b.front && c.front) || !(a.in_image || b.in_image || c.in_image)) continue;
      face.last_seen_seq = fr.seq;
      if (a.in_view && b.in_view && c.in_view) {
        TexView v;
        v.seq = fr.seq;
        v.resolution = view_resolution({a.p_cam_tex, b.p_cam_tex, c.p_cam_tex});
        v.score = v.resolution < 0 ? -1 : v.resolution * fr.sharp;
        v.px = {a.px_tex_undist, b.px_tex_undist, c.px_tex_undist};
        texture.record_view(f, v);
      }
      visible_faces.push_back(f);
      bin_face(face, static_cast<int>(visible_faces.size()) - 1);
    }
    return visible_faces;
  }

  // Step 3: samples new points away from the visible window vertices, with
  // a robust depth, and not on a visible face's plane (eq. 4). Returns the
  // Delaunay input: the visible window vertices, then the new points.
  TriangulationInput sample_new_points(const Frame& fr, const CornerImage& corners,
                                       const std::vector<int>& visible_faces, MappingFrameStats* st) const {
    const MapperInput& in = *fr.in;
    TriangulationInput t;
    std::vector<Eigen::Vector2d> occupied;
    std::vector<double> occupied_z;
    for (int i = 0; i < static_cast<int>(local.size()); ++i)
      if (local[i].visible) {
        occupied.push_back(local[i].px_raw);
        occupied_z.push_back(local[i].p_cam.z());
        t.tri_local.push_back(i);
        t.pts2d.push_back(local[i].px_undist);
      }
    st->window_vertices = static_cast<int>(t.tri_local.size());
    const std::vector<Eigen::Vector2d> corners_px = select_corners(corners, occupied, opt, &occupied_z, &in.depth_m);
    st->sampled = static_cast<int>(corners_px.size());
    t.fresh.reserve(corners_px.size());
    for (Eigen::Vector2d px : corners_px) {
      double d = 0;
      if (foreground_depth(in.depth_m, &px, opt, &d) != DepthVerdict::kOk) {
        ++st->rejected_depth;
        continue;
      }
      NewPoint np;
      np.px_raw = px;
      np.px_undist = camera.undistort_point(px);
      np.p_cam = camera.unproject_undistorted(np.px_undist, d);  // in the camera of its row
      if (fr.rs_on) np.p_cam = fr.rs.T_cam_camrow(px.y()) * np.p_cam;  // in the camera at the pose time
      // eq. 4: inside a projected triangle, keep only if off its plane.
      bool near_plane = false;
      const double dmin = opt.d_min_m + opt.d_min_rel * d;
      for (int id : bins[static_cast<size_t>(bin_y(np.px_undist.y())) * bins_nx + bin_x(np.px_undist.x())]) {
        const Face& face = faces[visible_faces[id]];
        const LocalVertex& a = local[vertices[face.v[0]].local];
        const LocalVertex& b = local[vertices[face.v[1]].local];
        const LocalVertex& c = local[vertices[face.v[2]].local];
        if (!point_in_triangle(np.px_undist, a.px_undist, b.px_undist, c.px_undist)) continue;
        if (point_plane_distance(a.p_cam, b.p_cam, c.p_cam, np.p_cam) <= dmin) {
          near_plane = true;
          break;
        }
      }
      if (near_plane) {
        ++st->rejected_plane;
        continue;
      }
      t.fresh.push_back(np);
      t.pts2d.push_back(np.px_undist);
    }
    st->new_points = static_cast<int>(t.fresh.size());
    return t;
  }

  // Adds a face of this frame's Delaunay input (indices into t->pts2d:
  // window vertices, then new points; new points used become vertices),
  // oriented counter-clockwise seen from this camera, in the window, with
  // this frame as its first texture view.
  void add_face(const Frame& fr, const Eigen::Vector3i& tri, const std::array<Eigen::Vector2d, 3>& px,
                const std::array<Eigen::Vector3d, 3>& pc, TriangulationInput* t) {
    const MapperInput& in = *fr.in;
    const int seq = fr.seq;
    const std::vector<int>& tri_local = t->tri_local;
    std::vector<NewPoint>& fresh = t->fresh;
    const int nw = static_cast<int>(tri_local.size());
    Face face;
    for (int k = 0; k < 3; ++k) {
      const int i = tri[k];
      if (i < nw) {
        face.v[k] = local[tri_local[i]].id;
      } else {
        NewPoint& np = fresh[i - nw];
        if (np.vertex < 0) {
          Vertex v;
          v.p_world = fr.T_world_camd * np.p_cam;
          v.p_anchor = fr.T_anchor_world * v.p_world;
          v.anchor = in.anchor_id;
          const Eigen::Vector2d px_c = fr.split ? camera.project(seen(fr, fr.T_color_depth * np.p_cam)) : np.px_raw;
          v.rgb_enhanced = scaled(rgb_at(in.color, px_c), fr.gain_enhanced);
          v.rgb_raw = scaled(rgb_at(*fr.raw_img, px_c), fr.gain_raw);
          np.vertex = static_cast<int>(vertices.size());
          v.mark = seq;
          v.local = static_cast<int>(local.size());
          vertices.push_back(v);
          anchors[in.anchor_id].vertices.push_back(np.vertex);
          LocalVertex lv;
          lv.id = np.vertex;
          lv.p_cam = np.p_cam;
          lv.px_undist = np.px_undist;
          lv.px_raw = np.px_raw;
          lv.p_cam_tex = np.p_cam;
          lv.px_tex_undist = np.px_undist;
          lv.front = lv.in_image = lv.visible = lv.made_now = true;
          local.push_back(lv);
        }
        face.v[k] = np.vertex;
      }
    }
    push_face(fr, face.v, px, pc);
  }

  // Adds the face of vertices `ids` (px, pc their undistorted pixels and
  // camera points) to the mesh and the window, counter-clockwise seen from
  // this camera (its normal facing it), with this frame as its first texture
  // view.
  void push_face(const Frame& fr, Eigen::Vector3i ids, std::array<Eigen::Vector2d, 3> px,
                 std::array<Eigen::Vector3d, 3> pc) {
    if ((pc[1] - pc[0]).cross(pc[2] - pc[0]).dot(pc[0]) > 0) {
      std::swap(ids[1], ids[2]);
      std::swap(px[1], px[2]);
      std::swap(pc[1], pc[2]);
    }
    const int seq = fr.seq;
    Face face;
    face.v = ids;
    face.created_seq = face.last_seen_seq = seq;
    face.in_window = true;
    for (int k = 0; k < 3; ++k) {
      const int a = vertices[face.v[k]].anchor;
      if ((k < 1 || a != vertices[face.v[0]].anchor) && (k < 2 || a != vertices[face.v[1]].anchor))
        anchors[a].faces.push_back(static_cast<int>(faces.size()));
    }
    TexView view;
    view.seq = seq;
    if (fr.split) {
      std::array<Eigen::Vector3d, 3> pt;
      for (int k = 0; k < 3; ++k) {
        pt[k] = fr.T_color_depth * pc[k];
        const Eigen::Vector3d q = seen(fr, pt[k]);
        px[k] = pt[k].z() > 1e-6 && q.z() > 1e-6 ? camera.project_undistorted(q) : px[k];
      }
      view.resolution = view_resolution(pt);
    } else {
      view.resolution = view_resolution(pc);
    }
    view.score = view.resolution < 0 ? -1 : view.resolution * fr.sharp;
    view.px = px;
    window_faces.push_back(static_cast<int>(faces.size()));
    faces.push_back(face);
    texture.add_face();
    texture.record_view(static_cast<int>(faces.size()) - 1, view);
  }

  // Step 4: re-triangulates the window vertices with the new points and
  // adds the triangles that use a new point (or fill a gap) and pass eq. 1-3
  // and the overlap test; new points used become vertices.
  void add_new_faces(const Frame& fr, const std::vector<int>& visible_faces, TriangulationInput* t,
                     MappingFrameStats* st) {
    const std::vector<int>& tri_local = t->tri_local;
    const std::vector<Eigen::Vector2d>& pts2d = t->pts2d;
    std::vector<NewPoint>& fresh = t->fresh;
    const int nw = static_cast<int>(tri_local.size());
    if (fresh.empty()) return;
    const std::vector<Eigen::Vector3i> tris = delaunay_triangulate(pts2d);
    for (const Eigen::Vector3i& tr : tris) {
      if (tr[0] < nw && tr[1] < nw && tr[2] < nw) {  // only old vertices: new only where it fills a gap
        if (!opt.fill_gaps) continue;
        const LocalVertex &la = local[tri_local[tr[0]]], &lb = local[tri_local[tr[1]]], &lc = local[tri_local[tr[2]]];
        if (!(la.in_image && lb.in_image && lc.in_image)) continue;
        if (is_visible_face(la, lb, lc, visible_faces)) continue;  // most of them: an existing face
      }
      std::array<Eigen::Vector2d, 3> px;
      std::array<Eigen::Vector3d, 3> pc;
      for (int k = 0; k < 3; ++k) {
        px[k] = pts2d[tr[k]];
        pc[k] = tr[k] < nw ? local[tri_local[tr[k]]].p_cam : fresh[tr[k] - nw].p_cam;
      }
      switch (classify_triangle(px, pc, opt.lp_px, opt.lv_m, opt.grazing_d, opt.lv_rel)) {
        case TriangleVerdict::kRejected2d: ++st->rejected_2d; continue;
        case TriangleVerdict::kRejectedEdge3d: ++st->rejected_edge_3d; continue;
        case TriangleVerdict::kRejectedAngle: ++st->rejected_angle; continue;
        case TriangleVerdict::kKept: break;
      }
      if (overlaps_window_surface(px, pc, visible_faces)) {
        ++st->rejected_overlap;
        continue;
      }
      if (opt.min_angle_deg > 0 && min_angle_deg(pc) < opt.min_angle_deg) {
        ++st->rejected_sliver;
        continue;
      }
      add_face(fr, tr, px, pc, t);
      ++st->kept;
    }
  }

  // Bins face `id` (its index in the list the bins refer to: visible_faces,
  // then close_holes' faces) by its projected box; a face seen very close is
  // too big to bin.
  void bin_face(const Face& face, int id) {
    const LocalVertex& a = local[vertices[face.v[0]].local];
    const LocalVertex& b = local[vertices[face.v[1]].local];
    const LocalVertex& c = local[vertices[face.v[2]].local];
    const double x0 = std::min({a.px_undist.x(), b.px_undist.x(), c.px_undist.x()});
    const double x1 = std::max({a.px_undist.x(), b.px_undist.x(), c.px_undist.x()});
    const double y0 = std::min({a.px_undist.y(), b.px_undist.y(), c.px_undist.y()});
    const double y1 = std::max({a.px_undist.y(), b.px_undist.y(), c.px_undist.y()});
    if (x1 - x0 > 4 * opt.lp_px || y1 - y0 > 4 * opt.lp_px) return;
    for (int by = bin_y(y0); by <= bin_y(y1); ++by)
      for (int bx = bin_x(x0); bx <= bin_x(x1); ++bx) bins[static_cast<size_t>(by) * bins_nx + bx].push_back(id);
  }

  // Whether the measured depth agrees with a candidate face (camera points
  // pc): at its centroid and three inner points (or the barycentric points
  // kW) the depth image holds a robust depth within d_min of the face's plane. A hole at an occlusion
  // edge (the seabed behind a rock) or where there is no depth stays open.
  bool depth_supports(const Frame& fr, const std::array<Eigen::Vector3d, 3>& pc,
                      const std::vector<std::array<double, 3>>& kW = kInnerPoints) const {
    for (const auto& w : kW) {
      const Eigen::Vector3d p = w[0] * pc[0] + w[1] * pc[1] + w[2] * pc[2];
      const Eigen::Vector3d p_row = seen(fr, p);
      if (p_row.z() <= 1e-6) return false;
      const Eigen::Vector2d px = camera.project(p_row);
      double d = 0;
      if (robust_depth(fr.in->depth_m, px, opt, &d) != DepthVerdict::kOk) return false;
      if (std::abs(d - p_row.z()) > opt.d_min_m + opt.d_min_rel * d) return false;
    }
    return true;
  }

  // A window face's local vertex indices, counter-clockwise in the image;
  // false for a face with no area there.
  bool image_ccw_locals(const Face& face, std::array<int, 3>* l) const {
    *l = {vertices[face.v[0]].local, vertices[face.v[1]].local, vertices[face.v[2]].local};
    const Eigen::Vector2d &p0 = local[(*l)[0]].px_undist, &p1 = local[(*l)[1]].px_undist, &p2 = local[(*l)[2]].px_undist;
    const double area2 = (p1.x() - p0.x()) * (p2.y() - p0.y()) - (p1.y() - p0.y()) * (p2.x() - p0.x());
    if (area2 < 0) std::swap((*l)[1], (*l)[2]);
    return area2 != 0;
  }

  // A directed edge a -> b of local vertex indices as one key.
  static uint64_t directed_key(int a, int b) { return (static_cast<uint64_t>(a) << 32) | static_cast<uint32_t>(b); }

  // The boundary of the window mesh in the image: each face's edges
  // directed counter-clockwise in the image (the face on their left). A
  // directed edge a->b whose reverse b->a no face has is a boundary; the
  // reversed edge b->a, with the hole (or the outside) on its left, goes
  // into boundary_edges when both ends are in the image.
  void collect_boundary_edges(const std::vector<int>& mesh_faces) {
    // A hole is a counter-clockwise cycle of reversed edges (faces that
    // overlap on one side of an edge do not hide it, as a count of faces
    // per edge would). Keys: the two local indices, smaller first, then whether the
    // edge runs from the larger; sorted, an edge's two directions are
    // neighbours.
    edge_keys.clear();
    for (int f : mesh_faces) {
      std::array<int, 3> l;
      if (!image_ccw_locals(faces[f], &l)) continue;
      for (int k = 0; k < 3; ++k) {
        const int a = l[k], b = l[(k + 1) % 3];
        edge_keys.push_back((static_cast<uint64_t>(std::min(a, b)) << 33) |
                            (static_cast<uint64_t>(std::max(a, b)) << 1) | (a > b ? 1u : 0u));
      }
    }
    std::sort(edge_keys.begin(), edge_keys.end());
    boundary_edges.clear();
    for (size_t i = 0; i < edge_keys.size();) {
      size_t j = i + 1;
      while (j < edge_keys.size() && (edge_keys[j] >> 1) == (edge_keys[i] >> 1)) ++j;
      const bool both = (edge_keys[i] & 1) != (edge_keys[j - 1] & 1);
      const int lo = static_cast<int>(edge_keys[i] >> 33), hi = static_cast<int>((edge_keys[i] >> 1) & 0xffffffffu);
      if (!both && local[lo].in_image && local[hi].in_image) {
        const bool from_hi = edge_keys[i] & 1;  // the face edge runs hi -> lo: the hole edge lo -> hi
        boundary_edges.push_back(from_hi ? std::pair<int, int>{lo, hi} : std::pair<int, int>{hi, lo});
      }
      i = j;
    }
  }

  // Step 4b (MappingOptions::close_holes): closes the small holes of the
  // window mesh seen in this frame. The visible window faces and this
  // frame's new ones are one mesh in the image; a cycle of at most
  // close_holes_max_edges boundary edges (with faces on one side only), inside the
  // image, bounds a hole when no face covers its inside: the gaps that open
  // between faces made from different views (the Delaunay of one view does
  // not tile what another view's made). Each such polygon is cut into
  // triangles (ear clipping in the image) that must pass eq. 1-3 and the
  // sliver rule (close_holes_slivers: a sliver only in a hole closed whole), must cover nothing already
  // covered (covers_window_surface) and must agree with the measured depth (depth_supports). Returns how
  // many faces were added.
  int close_holes(const Frame& fr, std::vector<int>* mesh_faces, size_t first_new) {
    for (size_t f = first_new; f < faces.size(); ++f) {
      mesh_faces->push_back(static_cast<int>(f));
      bin_face(faces[f], static_cast<int>(mesh_faces->size()) - 1);
    }
    collect_boundary_edges(*mesh_faces);
    // The boundary as directed adjacency lists (CSR).
    const int n = static_cast<int>(local.size());
    adj_start.assign(static_cast<size_t>(n) + 1, 0);
    for (const auto& e : boundary_edges) ++adj_start[e.first + 1];
    for (int i = 0; i < n; ++i) adj_start[i + 1] += adj_start[i];
    adj.resize(static_cast<size_t>(adj_start[n]));
    {
      std::vector<int>& fill = bfs_depth;  // reused as the insertion cursor
      fill.assign(adj_start.begin(), adj_start.end() - 1);
      for (const auto& [a, b] : boundary_edges) adj[fill[a]++] = b;
    }
    const int max_edges = opt.close_holes_max_edges;
    tried.clear();
    bfs_parent.assign(static_cast<size_t>(n), -1);
    bfs_depth.assign(static_cast<size_t>(n), 0);
    bfs_stamp.assign(static_cast<size_t>(n), -1);
    std::vector<int>& queue = bfs_queue;
    std::vector<int>& cycle = bfs_cycle;
    int added = 0, bfs = 0;
    for (const auto& [a, b] : boundary_edges) {
      if (tried.count(directed_key(a, b))) continue;
      // Shortest directed boundary path b -> a: with a -> b, a cycle.
      ++bfs;
      queue.assign(1, b);
      bfs_stamp[b] = bfs;
      bfs_parent[b] = -1;
      bfs_depth[b] = 0;
      bool found = false;
      for (size_t qi = 0; qi < queue.size() && !found && queue.size() < 256; ++qi) {
        const int u = queue[qi];
        if (bfs_depth[u] + 1 >= max_edges) continue;
        for (int e = adj_start[u]; e < adj_start[u + 1]; ++e) {
          const int w = adj[e];
          if (w == a) {
            bfs_parent[a] = u;
            found = true;
            break;
          }
          if (bfs_stamp[w] == bfs) continue;
          bfs_stamp[w] = bfs;
          bfs_parent[w] = u;
          bfs_depth[w] = bfs_depth[u] + 1;
          queue.push_back(w);
        }
      }
      if (!found) continue;
      // a, its parent, ..., b is the cycle backwards.
      cycle.clear();
      for (int u = a; u != -1; u = u == b ? -1 : bfs_parent[u]) cycle.push_back(u);
      std::reverse(cycle.begin(), cycle.end());
      std::rotate(cycle.begin(), cycle.end() - 1, cycle.end());  // a, b, ...
      for (size_t i = 0; i < cycle.size(); ++i) tried.insert(directed_key(cycle[i], cycle[(i + 1) % cycle.size()]));
      added += fill_polygon(fr, cycle, mesh_faces);
    }
    return added;
  }

  // Whether a boundary vertex of close_notches other than a, b and c lies
  // inside the triangle (a, b, c) in the image.
  bool holds_boundary_vertex(int a, int b, int c) const {
    const Eigen::Vector2d &pa = local[a].px_undist, &pb = local[b].px_undist, &pc = local[c].px_undist;
    const Eigen::Vector2d lo = pa.cwiseMin(pb).cwiseMin(pc), hi = pa.cwiseMax(pb).cwiseMax(pc);
    for (int by = bin_y(lo.y()); by <= bin_y(hi.y()); ++by)
      for (int bx = bin_x(lo.x()); bx <= bin_x(hi.x()); ++bx) {
        const size_t cell = static_cast<size_t>(by) * bins_nx + bx;
        for (int k = notch_bin_start[cell]; k < notch_bin_start[cell + 1]; ++k) {
          const int q = notch_bin_items[k];
          if (q == a || q == b || q == c || notch_next[q] == -1) continue;
          const Eigen::Vector2d& p = local[q].px_undist;
          if (p.x() < lo.x() || p.x() > hi.x() || p.y() < lo.y() || p.y() > hi.y()) continue;
          if (point_in_triangle(p, pa, pb, pc)) return true;
        }
      }
    return false;
  }

  // Step 4c (MappingOptions::close_notches_angle_deg): closes the notches of
  // the window mesh's boundary in the image. A boundary vertex b with one
  // boundary edge in (a -> b) and one out (b -> c), whose corner on the
  // uncovered side is convex and narrower than the bound, is the tip of a
  // wedge-shaped gap: a crack that runs in from the border (a hole that
  // close_holes never sees as a cycle) or a tooth of a ragged border. The
  // face (a, b, c) closes the tip where it passes the tests of a closing
  // face and holds no other boundary vertex; the boundary then runs a -> c,
  // and the zip goes on at the narrower of the corners at a and c. A sliver
  // is kept only where a later face of the same zip covers its open edge, so
  // none lies on the border (as close_holes_slivers). Returns the faces added.
  int close_notches(const Frame& fr, std::vector<int>* mesh_faces, size_t first_closing) {
    // The boundary close_holes found (boundary_edges), updated with the faces
    // it added: a face edge x -> y closes the boundary edge x -> y, or opens
    // y -> x.
    notch_edges.clear();
    for (const auto& [a, b] : boundary_edges) notch_edges.insert(directed_key(a, b));
    for (size_t f = first_closing; f < faces.size(); ++f) {
      std::array<int, 3> l;
      if (!image_ccw_locals(faces[f], &l)) continue;
      for (int k = 0; k < 3; ++k) {
        const int x = l[k], y = l[(k + 1) % 3];
        if (!notch_edges.erase(directed_key(x, y)) && local[x].in_image && local[y].in_image) notch_edges.insert(directed_key(y, x));
      }
    }
    const int n = static_cast<int>(local.size());
    // The unique boundary successor and predecessor of each vertex (-1: none, -2: several).
    notch_next.assign(static_cast<size_t>(n), -1);
    notch_prev.assign(static_cast<size_t>(n), -1);
    for (const uint64_t e : notch_edges) {
      const int a = static_cast<int>(e >> 32), b = static_cast<int>(e & 0xffffffffu);
      notch_next[a] = notch_next[a] == -1 ? b : -2;
      notch_prev[b] = notch_prev[b] == -1 ? a : -2;
    }
    // The boundary vertices by image bin (CSR), for the test that a notch face holds none.
    std::vector<int>& verts = bfs_cycle;
    verts.clear();
    for (int i = 0; i < n; ++i)
      if (notch_next[i] != -1) verts.push_back(i);
    const auto bin_of = [this](const Eigen::Vector2d& p) { return bin_y(p.y()) * bins_nx + bin_x(p.x()); };
    notch_bin_start.assign(static_cast<size_t>(bins_nx) * bins_ny + 1, 0);
    for (const int i : verts) ++notch_bin_start[bin_of(local[i].px_undist) + 1];
    for (size_t i = 1; i < notch_bin_start.size(); ++i) notch_bin_start[i] += notch_bin_start[i - 1];
    notch_bin_items.resize(verts.size());
    {
      std::vector<int>& fill = bfs_depth;  // the insertion cursor
      fill.assign(notch_bin_start.begin(), notch_bin_start.end() - 1);
      for (const int i : verts) notch_bin_items[fill[bin_of(local[i].px_undist)]++] = i;
    }
    const auto P = [this](int i) -> const Eigen::Vector2d& { return local[i].px_undist; };
    const double cos_max = std::cos(opt.close_notches_angle_deg * M_PI / 180.0);
    // The cosine of the corner a -> b -> c on the uncovered side (left of the
    // boundary) where it is convex, else -2.
    const auto corner_cos = [&](int a, int b, int c) {
      if (a < 0 || c < 0 || a == c) return -2.0;
      const Eigen::Vector2d u = P(a) - P(b), v = P(c) - P(b);
      if (!(u.x() * v.y() - u.y() * v.x() < 0)) return -2.0;
      return u.dot(v) / (u.norm() * v.norm() + 1e-12);
    };
    struct Zip {
      int a, b, c;
      bool thin;
    };
    std::vector<Zip> zip;
    std::vector<int>& work = bfs_queue;
    work.assign(verts.begin(), verts.end());
    int added = 0;
    while (!work.empty()) {
      int b = work.back();
      work.pop_back();
      if (notch_next[b] < 0 || notch_prev[b] < 0) continue;
      int a = notch_prev[b], c = notch_next[b];
      zip.clear();
      // The boundary as the zip leaves it: prev(a) -> a -> c -> next(c).
      while (true) {
        if (notch_next[c] == a || corner_cos(a, b, c) < cos_max) break;  // a 3-cycle is close_holes' hole
        if (holds_boundary_vertex(a, b, c)) break;
        const std::array<Eigen::Vector2d, 3> px{P(a), P(b), P(c)};
        const std::array<Eigen::Vector3d, 3> pc{local[a].p_cam, local[b].p_cam, local[c].p_cam};
        if (!closing_face_ok(fr, px, pc, *mesh_faces)) break;
        zip.push_back({a, b, c, opt.min_angle_deg > 0 && min_angle_deg(pc) < opt.min_angle_deg});
        const int pa = notch_prev[a], nc = notch_next[c];
        const double at_a = pa >= 0 && pa != b ? corner_cos(pa, a, c) : -2.0;
        const double at_c = nc >= 0 && nc != b ? corner_cos(a, c, nc) : -2.0;
        if (std::max(at_a, at_c) < cos_max || static_cast<int>(zip.size()) >= n) break;
        if (at_a >= at_c) {
          b = a;
          a = pa;
        } else {
          b = c;
          c = nc;
        }
      }
      while (!zip.empty() && zip.back().thin) zip.pop_back();  // its open edge would lie on the border
      for (const Zip& z : zip) {
        const std::array<Eigen::Vector2d, 3> px{P(z.a), P(z.b), P(z.c)};
        const std::array<Eigen::Vector3d, 3> pc{local[z.a].p_cam, local[z.b].p_cam, local[z.c].p_cam};
        push_face(fr, Eigen::Vector3i(local[z.a].id, local[z.b].id, local[z.c].id), px, pc);
        mesh_faces->push_back(static_cast<int>(faces.size()) - 1);
        bin_face(faces.back(), static_cast<int>(mesh_faces->size()) - 1);
        notch_next[z.a] = z.c;
        notch_prev[z.c] = z.a;
        notch_next[z.b] = notch_prev[z.b] = -1;
      }
      if (!zip.empty()) {
        work.push_back(zip.back().a);
        work.push_back(zip.back().c);
      }
      added += static_cast<int>(zip.size());
    }
    return added;
  }

  // Ear-clips the polygon of local vertices `poly` (counter-clockwise in the
  // image) into faces that pass the tests of close_holes, the best-shaped
  // ear (largest smallest angle) first; a polygon that is clockwise or not
  // simple in the image is left. With close_holes_slivers, a polygon whose
  // cut has a sliver is closed whole or not at all, so a sliver closes a
  // crack and never lies on the mesh's border. Returns the faces added.
  int fill_polygon(const Frame& fr, std::vector<int> poly, std::vector<int>* mesh_faces) {
    const auto P = [this](int i) -> const Eigen::Vector2d& { return local[i].px_undist; };
    double area2 = 0;
    for (size_t i = 0; i < poly.size(); ++i) {
      const Eigen::Vector2d &p = P(poly[i]), &q = P(poly[(i + 1) % poly.size()]);
      area2 += p.x() * q.y() - q.x() * p.y();
    }
    if (area2 < 1e-9) return 0;  // clockwise: the outline of faces, not a hole
    const auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
      return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
    };
    const auto angle = [this](int a, int b, int c) {
      return min_angle_deg({local[a].p_cam, local[b].p_cam, local[c].p_cam});
    };
    std::vector<std::array<int, 3>> ears;
    while (poly.size() > 3) {
      const size_t m = poly.size();
      size_t best = m;
      double best_angle = -1;
      for (size_t i = 0; i < m; ++i) {
        const int ip = poly[(i + m - 1) % m], ic = poly[i], in = poly[(i + 1) % m];
        if (cross(P(ip), P(ic), P(in)) <= 0) continue;  // reflex (or flat) corner
        bool inside = false;
        for (size_t j = 0; j < m && !inside; ++j) {
          const int q = poly[j];
          if (q == ip || q == ic || q == in) continue;
          inside = point_in_triangle(P(q), P(ip), P(ic), P(in));
        }
        if (inside) continue;
        const double a = angle(ip, ic, in);
        if (a > best_angle) {
          best_angle = a;
          best = i;
        }
      }
      if (best == m) return 0;  // not simple: leave it
      ears.push_back({poly[(best + m - 1) % m], poly[best], poly[(best + 1) % m]});
      poly.erase(poly.begin() + static_cast<std::ptrdiff_t>(best));
    }
    ears.push_back({poly[0], poly[1], poly[2]});
    struct Ear {
      std::array<Eigen::Vector2d, 3> px;
      std::array<Eigen::Vector3d, 3> pc;
      Eigen::Vector3i ids;
    };
    std::vector<Ear> keep;
    bool sliver = false;
    for (const auto& e : ears) {
      Ear ear;
      for (int k = 0; k < 3; ++k) {
        ear.px[k] = local[e[k]].px_undist;
        ear.pc[k] = local[e[k]].p_cam;
        ear.ids[k] = local[e[k]].id;
      }
      const bool thin = opt.min_angle_deg > 0 && min_angle_deg(ear.pc) < opt.min_angle_deg;
      if ((thin && !opt.close_holes_slivers) || !closing_face_ok(fr, ear.px, ear.pc, *mesh_faces)) continue;
      keep.push_back(ear);
      sliver = sliver || thin;
    }
    // A sliver only in a hole closed whole: each of its edges then has a face on both sides.
    if (sliver && keep.size() < ears.size()) return 0;
    for (const Ear& ear : keep) {
      push_face(fr, ear.ids, ear.px, ear.pc);
      mesh_faces->push_back(static_cast<int>(faces.size()) - 1);
      bin_face(faces.back(), static_cast<int>(mesh_faces->size()) - 1);
    }
    return static_cast<int>(keep.size());
  }

  // Eq. 1-3 for a closing face, except that one too long for eq. 1 or 2,
  // within close_holes_length_factor times their bounds, passes where the
  // measured depth lies on it at the ten points of kHoleW: the length rules
  // stand in for a depth-edge test, and in a hole whose samples lacked depth
  // no shorter face can close it.
  bool closing_face_shape_ok(const Frame& fr, const std::array<Eigen::Vector2d, 3>& px,
                             const std::array<Eigen::Vector3d, 3>& pc) const {
    const TriangleVerdict v = classify_triangle(px, pc, opt.lp_px, opt.lv_m, opt.grazing_d, opt.lv_rel);
    if (v == TriangleVerdict::kKept) return true;
    const double k = opt.close_holes_length_factor;
    if (k <= 1 || (v != TriangleVerdict::kRejected2d && v != TriangleVerdict::kRejectedEdge3d)) return false;
    return classify_triangle(px, pc, k * opt.lp_px, k * opt.lv_m, opt.grazing_d, k * opt.lv_rel) ==
               TriangleVerdict::kKept &&
           depth_supports(fr, pc, kHoleW);
  }

  // Whether a closing face passes eq. 1-3, covers nothing already covered
  // (tested on a finer pattern than eq. 4's) and lies on the measured depth.
  bool closing_face_ok(const Frame& fr, const std::array<Eigen::Vector2d, 3>& px,
                       const std::array<Eigen::Vector3d, 3>& pc, const std::vector<int>& mesh_faces) const {
    if (!closing_face_shape_ok(fr, px, pc)) return false;
    return !covers_window_surface(px, pc, mesh_faces, kHoleW, 1) && depth_supports(fr, pc);
  }

  // Step 5: depth fusion: a window vertex seen again, with a measured depth
  // near where it is predicted, moves to the running mean of its
  // observations (each on the ray that sees it), so the surface agrees with
  // all the frames that saw it rather than with the one that made it.
  void fuse_depth(const Frame& fr) {
    MappingOptions dopt = opt;
    dopt.depth_window_radius_px = std::min(opt.depth_window_radius_px, 1);
    for (LocalVertex& lv : local) {
      if (!lv.in_image || lv.made_now) continue;
      Vertex& v = vertices[lv.id];
      if (v.observations >= opt.fuse_observations) continue;
      const Eigen::Vector3d p_row = seen(fr, lv.p_cam);
      double d = 0;
      if (p_row.z() <= 1e-6 || robust_depth(fr.in->depth_m, lv.px_raw, dopt, &d) != DepthVerdict::kOk) continue;
      if (std::abs(d - p_row.z()) > opt.d_min_m + opt.d_min_rel * d) continue;
      Eigen::Vector3d q = p_row * (d / p_row.z());
      if (fr.rs_on) q = fr.rs.T_cam_camrow(lv.px_raw.y()) * q;
      const Eigen::Vector3d q_world = fr.T_world_camd * q;
      const double w = 1.0 / (v.observations + 1);
      v.p_world = (1 - w) * v.p_world + w * q_world;
      v.p_anchor = anchors[v.anchor].T_world_anchor.inverse() * v.p_world;
      ++v.observations;
    }
  }

  MappingFrameStats integrate(const MapperInput& input) {
    Stopwatch watch;
    const CpuStopwatch cpu;  // the per-frame cost without waits for a core
    MappingFrameStats st;
    st.frame = input.frame_index;
    st.stamp = input.stamp_s;
    check_input(input);
    // The frame's corner response and grey image (the refinement's too).
    const CornerImage corners = compute_corner_image(input.color, opt);
    MapperInput refined;
    if (opt.refine_poses) refined = refine_pose(input, corners, &st);
    const MapperInput& in = opt.refine_poses ? refined : input;
    st.T_world_cam = in.T_world_cam;
    Frame fr = begin_frame(in, corners.sharpness);

    // 1. Project the window's vertices into this frame, after faces not
    // seen for N frames have left the window and revisited ones came back.
    st.revisited = update_window(fr);
    st.window_triangles = static_cast<int>(window_faces.size());
    project_window(fr);

    // Exposure: the gain of this frame against the map's colours.
    if (opt.exposure_compensation) {
      fr.gain_enhanced = frame_exposure_gain(in.color, &Vertex::rgb_enhanced);
      fr.gain_raw = opt.texture_raw() ? frame_exposure_gain(*fr.raw_img, &Vertex::rgb_raw) : 1.0;
    }
    texture.begin_frame(fr.seq, fr.gain_enhanced, fr.gain_raw);

    // 2. Visible window faces: texture candidates, and binned for eq. 4.
    const std::vector<int> visible_faces = visible_window_faces(fr);

    // 3. Sample new points away from the visible window vertices.
    TriangulationInput tri = sample_new_points(fr, corners, visible_faces, &st);

    // 4. Re-triangulate window vertices with the new points; keep the
    // triangles that use a new point and pass eq. 1-3.
    const size_t first_new = faces.size();
    add_new_faces(fr, visible_faces, &tri, &st);

    // 4b. Close the small holes between window faces.
    if (opt.close_holes && fr.seq % opt.close_holes_every == 0) {
      std::vector<int> mesh_faces = visible_faces;
      const size_t first_closing = faces.size();
      st.filled = close_holes(fr, &mesh_faces, first_new);
      if (opt.close_notches_angle_deg > 0) st.filled += close_notches(fr, &mesh_faces, first_closing);
    }

    // 5. Depth fusion of the window vertices seen again.
    if (opt.fuse_observations > 1 || opt.revisit_correct) fuse_depth(fr);

    // 6. Keep this frame's images while it may be a best view; bake the
    // patches of the image that leaves.
    texture.end_frame(in.color, *fr.raw_img);

    st.vertices = vertices.size();
    st.triangles = faces.size() - removed_faces;
    st.time_ms = watch.elapsed_ms();
    st.cpu_ms = cpu.elapsed_ms();
    return st;
  }

  TexturedMesh build_mesh(TextureSource source) const {
    TexturedMesh m;
    m.positions.reserve(vertices.size());
    m.colors.reserve(vertices.size());
    for (const Vertex& v : vertices) {
      m.positions.push_back(v.p_world.cast<float>());
      m.colors.push_back(source == TextureSource::kEnhanced ? v.rgb_enhanced : v.rgb_raw);
    }
    m.faces.reserve(faces.size());
    for (const Face& f : faces) m.faces.push_back(f.v);
    m.atlas_encoding = opt.atlas_encoding();
    const bool textured = source == TextureSource::kEnhanced ? opt.texture_enhanced() : opt.texture_raw();
    if (textured && !faces.empty()) texture.texture_mesh(source, &m);
    if (removed_faces > 0) drop_removed(&m);
    return m;
  }

  // Drops the removed faces (and their uvs) and the vertices no face uses
  // any more from a mesh of all faces in id order.
  void drop_removed(TexturedMesh* m) const {
    const bool uv = m->face_uvs.size() == faces.size();
    std::vector<int> new_index(vertices.size(), -1);
    size_t nf = 0;
    for (size_t f = 0; f < faces.size(); ++f) {
      if (faces[f].removed) continue;
      for (int k = 0; k < 3; ++k) new_index[static_cast<size_t>(faces[f].v[k])] = 0;
      m->faces[nf] = m->faces[f];
      if (uv) {
        m->face_uvs[nf] = m->face_uvs[f];
        m->face_page[nf] = m->face_page[f];
      }
      ++nf;
    }
    m->faces.resize(nf);
    if (uv) {
      m->face_uvs.resize(nf);
      m->face_page.resize(nf);
    }
    size_t nv = 0;
    for (size_t v = 0; v < vertices.size(); ++v) {
      if (new_index[v] < 0) continue;
      new_index[v] = static_cast<int>(nv);
      m->positions[nv] = m->positions[v];
      m->colors[nv] = m->colors[v];
      ++nv;
    }
    m->positions.resize(nv);
    m->colors.resize(nv);
    for (Eigen::Vector3i& f : m->faces)
      for (int k = 0; k < 3; ++k) f[k] = new_index[static_cast<size_t>(f[k])];
  }
};


MeshMapper::MeshMapper(const PinholeCamera& camera, const MappingOptions& options)
    : impl_(std::make_unique<Impl>(camera, options)) {}
MeshMapper::~MeshMapper() = default;
MeshMapper::MeshMapper(MeshMapper&&) noexcept = default;
MeshMapper& MeshMapper::operator=(MeshMapper&&) noexcept = default;

MappingFrameStats MeshMapper::integrate(const MapperInput& input) { return impl_->integrate(input); }
void MeshMapper::update_poses(const std::map<int, Pose>& T_world_anchor) { impl_->update_poses(T_world_anchor); }
SurfaceMergeStats MeshMapper::merge_duplicate_surfaces(const std::vector<int>& moved_anchor_ids) {
  return impl_->merge_duplicate_surfaces(moved_anchor_ids);
}
TexturedMesh MeshMapper::build_mesh(TextureSource source) const { return impl_->build_mesh(source); }
bool MeshMapper::has_texture(TextureSource source) const {
  return source == TextureSource::kEnhanced ? impl_->opt.texture_enhanced() : impl_->opt.texture_raw();
}
void MeshMapper::set_atlas_spill_dir(const std::string& dir) { impl_->texture.set_spill_dir(dir); }
size_t MeshMapper::atlas_pages() const { return impl_->texture.num_pages(); }
size_t MeshMapper::final_atlas_pages() const { return impl_->texture.final_pages(); }
size_t MeshMapper::num_vertices() const { return impl_->vertices.size(); }
size_t MeshMapper::num_triangles() const { return impl_->faces.size() - impl_->removed_faces; }
const MappingOptions& MeshMapper::options() const { return impl_->opt; }
const PinholeCamera& MeshMapper::camera() const { return impl_->camera; }

}  // namespace seamesh
