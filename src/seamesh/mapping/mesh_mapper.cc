#include "seamesh/mapping/mesh_mapper.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <deque>
#include <limits>
#include <tuple>
#include <unordered_map>

#include "seamesh/core/error.h"
#include "seamesh/core/timer.h"
#include "seamesh/mapping/delaunay.h"
#include "seamesh/mapping/point_sampler.h"
#include "seamesh/mapping/pose_refiner.h"
#include "seamesh/mapping/texture_atlas.h"
#include "seamesh/mapping/triangle_filter.h"
#include "seamesh/render/rolling_shutter.h"

namespace seamesh {

std::string mapping_csv_header() {
  return "frame,stamp,time_ms,sampled,kept,rejected_2d,rejected_edge_3d,rejected_angle,vertices,triangles,"
         "rejected_depth,rejected_plane,rejected_overlap,new_points,window_vertices,window_triangles,cpu_ms,revisited,"
         "refine_points,refine_mm,refine_deg";
}

std::string mapping_csv_row(const MappingFrameStats& s) {
  return fmt::format("{},{:.6f},{:.3f},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.3f},{},{},{:.2f},{:.3f}", s.frame,
                     s.stamp, s.time_ms, s.sampled, s.kept, s.rejected_2d, s.rejected_edge_3d, s.rejected_angle,
                     s.vertices, s.triangles, s.rejected_depth, s.rejected_plane, s.rejected_overlap, s.new_points,
                     s.window_vertices, s.window_triangles, s.cpu_ms, s.revisited, s.refine_points, s.refine_mm,
                     s.refine_deg);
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

// A view of a face: a texture source.
struct TexView {
  int seq = -1;
  double score = -1.0;       // |cos| * fx / depth * sharpness^w (MeshMapper::Impl::view_score)
  double resolution = -1.0;  // |cos| * fx / depth: texels per metre the view can give
  std::array<Eigen::Vector2d, 3> px;  // the vertices' undistorted pixels in it
};

struct Face {
  Eigen::Vector3i v;
  int created_seq = -1;
  int last_seen_seq = -1;  // the face is in the window while seen in the last N frames
  bool in_window = false;
  // In the index of final faces (MappingOptions::revisit), in voxel `cell`
  // (a face stays listed once it has left the window; the lookup skips it
  // while it is back in the window).
  bool indexed = false;
  uint64_t cell = 0;
  // Back in the window after it had left: for this pass a clearly better
  // score (sharper, say) restarts its patch, whatever texture_views is.
  bool revisit_rebake = false;
  // Views not blended into the patch yet, best score first: at most
  // MappingOptions::texture_views - blended. Their images are all in the
  // store: each is blended in when its image leaves it.
  std::vector<TexView> views;
  bool pending() const { return !views.empty(); }
  // The patch in the atlas: laid out on the reference view `ref` (the best
  // view of its first bake), at `slot`; `blended` views of total weight
  // `blend_w` are averaged into it (0: no patch yet).
  TexView ref;
  int blended = 0;
  double blend_w = 0.0;
  PatchRect rect;
  AtlasPacker::Slot slot;
  std::array<Eigen::Vector2f, 3> uv;
};

// A recent frame's images, kept for texturing while they may be a best view.
struct StoredFrame {
  int seq = -1;
  cv::Mat enhanced, raw;   // only the sources in use
  // Colour scale that brings each image to the map's exposure
  // (MappingOptions::exposure_compensation; 1 when off).
  double gain_enhanced = 1.0, gain_raw = 1.0;
  std::vector<int> viewers;  // faces that took this frame as a view (stale entries are skipped)
  // Once out of the window the frame is "leaving": the faces it still owes
  // a view (`bake`, in start_leaving's order) get it, a budget of texels per
  // frame, and it leaves the store when they are all done.
  bool leaving = false;
  std::vector<int> bake;
  size_t next_bake = 0;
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

// CPU time of the calling thread: the per-frame cost without the time the
// thread waits for a core on a loaded machine.
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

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

}  // namespace

struct MeshMapper::Impl {
  PinholeCamera camera;
  MappingOptions opt;
  std::vector<Vertex> vertices;
  std::vector<Face> faces;
  struct Anchor {
    Pose T_world_anchor;
    std::vector<int> vertices;
    // Faces whose first vertex is anchored here, re-keyed in the index of
    // final faces when the anchor moves. A face whose other vertices belong
    // to other anchors is not re-keyed when only those move; its centroid
    // moves by a fraction of their correction, which matters for the 0.2 m
    // voxels only after large (loop-closure) corrections.
    std::vector<int> faces;
  };
  std::unordered_map<int, Anchor> anchors;
  std::deque<StoredFrame> store;  // the last N frames' images
  std::vector<int> window_faces;  // faces seen in the last N frames
  // Final faces by the voxel of their centroid (MappingOptions::revisit).
  std::unordered_map<uint64_t, std::vector<int>> final_cells;
  int next_seq = 0;
  // refine_poses: the last frame's correction of its given pose (world
  // frame, T_refined = correction * T_given), carried to the next frame.
  Pose correction = Pose::Identity();
  AtlasPacker packer;
  std::vector<cv::Mat> pages_enhanced, pages_raw;
  // Rows of each page cleared so far. A new page (12 MB at 2048^2) is not
  // cleared at once: that, with the page faults of first touch, cost one
  // frame ~40 ms. The shelf packer fills a page top-down, so rows are cleared
  // just ahead of the patches written into them; build_mesh clears the rest.
  mutable std::vector<int> cleared_enhanced, cleared_raw;

  // Per-frame scratch, kept to avoid reallocations.
  std::vector<LocalVertex> local;
  std::vector<std::vector<int>> bins;
  int bins_nx = 0, bins_ny = 0;
  static constexpr double kBinPx = 16.0;
  static constexpr double kRebakeGain = 1.25;
  static constexpr int kOverlapHits = 2;  // see overlaps_window_surface
  static constexpr int kMinGainSamples = 30;
  static constexpr double kMaxGain = 1.6;
  // At most this many leaving frames wait for their patches; beyond, the
  // oldest is baked at once (bounds the store at window_frames + this).
  static constexpr int kMaxLeaving = 4;
  // Depth sample spacing of the revisit lookup, pixels.
  static constexpr int kRevisitStepPx = 16;
  std::vector<uint64_t> revisit_keys;  // scratch
  struct GridRay {
    int x, y;
    Eigen::Vector3d ray;
  };
  std::vector<GridRay> revisit_rays;

  Impl(const PinholeCamera& c, const MappingOptions& o) : camera(c), opt(o), packer(o.atlas_page_px) {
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
  double view_score(const std::array<Eigen::Vector3d, 3>& p, double sharp) const {
    const double r = view_resolution(p);
    return r < 0 ? -1 : r * sharp;
  }

  uint64_t cell_key(const Eigen::Vector3d& p) const {
    uint64_t key = 0;
    for (int k = 0; k < 3; ++k) {
      const int64_t c = static_cast<int64_t>(std::floor(p[k] / opt.revisit_cell_m)) + (int64_t{1} << 20);
      key = (key << 21) | (static_cast<uint64_t>(std::clamp<int64_t>(c, 0, (int64_t{1} << 21) - 1)));
    }
    return key;
  }
  Eigen::Vector3d centroid(const Face& f) const {
    return (vertices[f.v[0]].p_world + vertices[f.v[1]].p_world + vertices[f.v[2]].p_world) / 3.0;
  }
  // A face leaves the window: list it among the final faces (once).
  void index_final(int id) {
    Face& f = faces[static_cast<size_t>(id)];
    if (f.indexed) return;
    f.indexed = true;
    f.cell = cell_key(centroid(f));
    final_cells[f.cell].push_back(id);
  }
  // Its vertices moved (update_poses): move it to the voxel it is in now.
  void reindex(int id) {
    Face& f = faces[static_cast<size_t>(id)];
    if (!f.indexed) return;
    const uint64_t key = cell_key(centroid(f));
    if (key == f.cell) return;
    std::vector<int>& old = final_cells[f.cell];
    const auto it = std::find(old.begin(), old.end(), id);
    if (it != old.end()) {
      *it = old.back();
      old.pop_back();
    }
    if (old.empty()) final_cells.erase(f.cell);
    f.cell = key;
    final_cells[key].push_back(id);
  }
  // Whether the measured depth confirms a final face: each vertex projects
  // into the image onto a depth within d_min of its own (the surface is
  // still there, and the poses agree with the ones that made it).
  bool depth_confirms(const Face& f, const cv::Mat& depth_m, const Pose& T_cam_world) const {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = T_cam_world * vertices[f.v[k]].p_world;
      if (p.z() <= 1e-6) return false;
      const Eigen::Vector2d px = camera.project(p);
      const int x = static_cast<int>(std::lround(px.x())), y = static_cast<int>(std::lround(px.y()));
      if (x < 0 || y < 0 || x >= depth_m.cols || y >= depth_m.rows) return false;
      const float d = depth_m.at<float>(y, x);
      if (!(d > 0) || std::abs(p.z() - d) > opt.d_min_m + opt.d_min_rel * d) return false;
    }
    return true;
  }

  // Brings back into the window the final faces in the voxels that this
  // frame's depth image sees (a sample every kRevisitStepPx) and that its
  // depth confirms (depth_confirms), each as if last seen N frames ago.
  // Returns how many came back.
  int revisit_final_faces(const cv::Mat& depth_m, const Pose& T_world_camd, const Pose& T_cam_world, int seq) {
    if (final_cells.empty()) return 0;
    std::vector<uint64_t>& keys = revisit_keys;
    keys.clear();
    for (const GridRay& r : revisit_rays) {
      const float d = depth_m.at<float>(r.y, r.x);
      if (!(d >= opt.min_depth_m && d <= opt.max_depth_m)) continue;
      keys.push_back(cell_key(T_world_camd * (r.ray * d)));
    }
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    int back = 0;
    for (uint64_t key : keys) {
      const auto it = final_cells.find(key);
      if (it == final_cells.end()) continue;
      for (int id : it->second) {
        Face& f = faces[static_cast<size_t>(id)];
        if (f.in_window || !depth_confirms(f, depth_m, T_cam_world)) continue;
        f.in_window = true;
        f.revisit_rebake = true;
        f.last_seen_seq = seq - opt.window_frames;
        window_faces.push_back(id);
        ++back;
      }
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
  // triangle that mostly fills a gap is kept. On tum_fr1_rpy_150 (GT poses,
  // revisits on), 1 -> 2: coverage 89.4 -> 91.5 %, SSIM 0.605 -> 0.632,
  // PSNR 18.74 -> 18.77 dB, depth error 1.21 -> 1.18 cm; on the demo's
  // synthetic dive 84.4 -> 89.1 % and SSIM 0.677 -> 0.760; plane cells
  // covered twice after a second pass (mesh_mapper_test) under 3 % -> 4.8 %.
  bool overlaps_window_surface(const std::array<Eigen::Vector2d, 3>& px, const std::array<Eigen::Vector3d, 3>& pc,
                               const std::vector<int>& visible_faces) const {
    static const double kW[4][3] = {{1 / 3.0, 1 / 3.0, 1 / 3.0}, {0.6, 0.2, 0.2}, {0.2, 0.6, 0.2}, {0.2, 0.2, 0.6}};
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
          if (++hits >= kOverlapHits) return true;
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

  // The colour scale that brings `img` to the map's exposure: the median,
  // over the window vertices seen in it, of (vertex colour) / (image colour),
  // each the sum of the three channels (a gain, as auto-exposure and the
  // sensor's gain apply; white balance is left alone). Vertex colours are
  // themselves scaled so, which holds the map at the first frame's
  // exposure. Dark or saturated samples say little and are skipped; with
  // fewer than kMinGainSamples, or a gain outside [1/kMaxGain, kMaxGain]
  // (the view changed, not the exposure), the scale is 1.
  double exposure_gain(const cv::Mat& img, std::array<uint8_t, 3> Vertex::*rgb) const {
    std::vector<double> r;
    r.reserve(local.size());
    for (const LocalVertex& lv : local) {
      if (!lv.in_image) continue;
      const std::array<uint8_t, 3>& m = vertices[lv.id].*rgb;
      const std::array<uint8_t, 3> c = rgb_at(img, lv.px_raw);
      const int sm = m[0] + m[1] + m[2], sc = c[0] + c[1] + c[2];
      const bool saturated = std::max({m[0], m[1], m[2], c[0], c[1], c[2]}) >= 250;
      if (sm < 60 || sc < 60 || saturated) continue;
      r.push_back(static_cast<double>(sm) / sc);
    }
    if (static_cast<int>(r.size()) < kMinGainSamples) return 1.0;
    std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
    const double g = r[r.size() / 2];
    return g >= 1.0 / kMaxGain && g <= kMaxGain ? g : 1.0;
  }

  // Frame `sf` sees face `id` (all vertices inside the image): a texture
  // view, kept if it is among the best-scored the face can still take. A
  // baked patch starts again from scratch (a new reference, re-packed) only
  // for a clearly better view, which bounds the atlas space spent on
  // re-texturing: with one view a sharper or closer one (the texture is that
  // view), with several a view of clearly higher resolution (the blend
  // already averages out blur).
  void record_view(int id, const TexView& v, StoredFrame& sf) {
    Face& f = faces[static_cast<size_t>(id)];
    if (f.blended > 0) {
      const bool better = opt.texture_views == 1 || f.revisit_rebake ? v.score > kRebakeGain * f.ref.score
                                                                     : v.resolution > kRebakeGain * f.ref.resolution;
      if (better) {
        f.blended = 0;
        f.blend_w = 0;
        f.revisit_rebake = false;
      }
    }
    const int room = opt.texture_views - f.blended;
    if (room <= 0 || !(v.score > 0)) return;
    const auto it = std::find_if(f.views.begin(), f.views.end(), [&](const TexView& o) { return o.score < v.score; });
    if (it - f.views.begin() >= room) return;
    f.views.insert(it, v);
    if (static_cast<int>(f.views.size()) > room) f.views.pop_back();
    sf.viewers.push_back(id);
  }

  const StoredFrame& frame_of(int seq) const {
    SEAMESH_CHECK(!store.empty(), "no stored frame");
    const int k = seq - store.front().seq;
    SEAMESH_CHECK(k >= 0 && k < static_cast<int>(store.size()), "best view left the image store");
    return store[static_cast<size_t>(k)];
  }

  // Clears rows [cleared, rows_needed) of a lazily cleared page.
  static void clear_rows(const cv::Mat& page, int& cleared, int rows_needed) {
    rows_needed = std::min(rows_needed, page.rows);
    if (rows_needed <= cleared) return;
    cv::Mat rows = page.rowRange(cleared, rows_needed);
    rows.setTo(cv::Scalar::all(0));
    cleared = rows_needed;
  }

  // Clears what is left of every page (before the pages are handed out).
  void clear_all_pages() const {
    for (auto [pages, cleared] : {std::pair{&pages_enhanced, &cleared_enhanced}, std::pair{&pages_raw, &cleared_raw}})
      for (size_t i = 0; i < pages->size(); ++i) clear_rows((*pages)[i], (*cleared)[i], (*pages)[i].rows);
  }

  // Texels a face's bake costs: its patch box (an upper bound of the
  // texels blended) times the views blended into it.
  double bake_cost(const Face& f, int only_seq) const {
    const PatchRect r = f.blended > 0 ? f.rect : patch_rect(f.views.front().px, opt.texel_density, opt.texture_margin_px);
    return static_cast<double>(r.w) * r.h * (only_seq >= 0 ? 1.0 : static_cast<double>(f.views.size()));
  }

  // What a bake did to one face: its reference view, patch and slot (new
  // ones when it had no patch), and the views and weight it blended in.
  struct Baked {
    TexView ref;
    PatchRect rect;
    AtlasPacker::Slot slot;
    int views = 0;
    double weight = 0;
  };

  // Blends the pending views of faces `ids` (all of them, or only the view
  // of frame only_seq) into their patches in `pe`/`pr` (enhanced / raw
  // pages, null: not made); a face without a patch
  // gets one packed by `pk`, laid out on its best pending view (new patches
  // are packed tallest first, what the shelf packer wants). Reports each
  // face through done(id, Baked). `cloned`: build_mesh works on shallow
  // copies, so a page is deep-copied before its first write. `cleared` (one
  // per page set, or null) is the lazily cleared row count of the mapper's
  // own pages; without it new pages are allocated cleared.
  template <class Done>
  void texture_faces(const std::vector<int>& ids, AtlasPacker& pk, std::vector<cv::Mat>* pe, std::vector<cv::Mat>* pr,
                     const Done& done, std::vector<bool>* cloned, int only_seq = -1,
                     std::vector<int>* cleared_e = nullptr, std::vector<int>* cleared_r = nullptr) const {
    struct Job {
      int id;
      Baked b;
    };
    std::vector<Job> jobs;
    jobs.reserve(ids.size());
    for (int id : ids) {
      const Face& f = faces[id];
      if (!f.pending()) continue;
      Job j{id, {}};
      j.b.ref = f.blended > 0 ? f.ref : f.views.front();
      j.b.rect = f.blended > 0 ? f.rect : patch_rect(j.b.ref.px, opt.texel_density, opt.texture_margin_px);
      jobs.push_back(j);
    }
    std::stable_sort(jobs.begin(), jobs.end(), [&](const Job& a, const Job& b) {
      const bool na = faces[a.id].blended == 0, nb = faces[b.id].blended == 0;
      return na != nb ? na : (na && a.b.rect.h > b.b.rect.h);
    });
    const int P = pk.page_px();
    std::vector<PatchView> views;
    for (Job& j : jobs) {
      const Face& f = faces[j.id];
      const bool fresh = f.blended == 0;
      j.b.slot = fresh ? pk.allocate(j.b.rect.w, j.b.rect.h) : f.slot;
      const AtlasPacker::Slot& slot = j.b.slot;
      for (auto [pages, source, gain, cleared] :
           {std::tuple{pe, &StoredFrame::enhanced, &StoredFrame::gain_enhanced, cleared_e},
            std::tuple{pr, &StoredFrame::raw, &StoredFrame::gain_raw, cleared_r}}) {
        if (!pages) continue;
        while (static_cast<int>(pages->size()) <= slot.page) {
          if (cleared) {
            pages->push_back(cv::Mat(P, P, CV_8UC3));
            cleared->push_back(0);
          } else {
            pages->push_back(cv::Mat(P, P, CV_8UC3, cv::Scalar::all(0)));
          }
        }
        // Include the packer's 1-texel gap below the patch.
        if (cleared) clear_rows((*pages)[slot.page], (*cleared)[slot.page], slot.y + j.b.rect.h + 1);
        if (cloned) {
          if (cloned->size() < pages->size()) cloned->resize(pages->size(), false);
          if (!(*cloned)[slot.page]) {
            (*pages)[slot.page] = (*pages)[slot.page].clone();
            (*cloned)[slot.page] = true;
          }
        }
        views.clear();
        j.b.weight = 0;
        for (const TexView& v : f.views) {
          if (only_seq >= 0 && v.seq != only_seq) continue;
          const double w = std::pow(v.score, opt.texture_blend_power);
          const StoredFrame& vf = frame_of(v.seq);
          views.push_back({&(vf.*source), v.px, w, vf.*gain});
          j.b.weight += w;
        }
        blend_patch(views, j.b.ref.px, fresh ? 0.0 : f.blend_w, opt.texture_margin_px, camera, j.b.rect,
                    opt.texel_density, (*pages)[slot.page](cv::Rect(slot.x, slot.y, j.b.rect.w, j.b.rect.h)));
      }
      j.b.views = only_seq >= 0 ? 1 : static_cast<int>(f.views.size());
      done(j.id, j.b);
    }
  }

  // The UVs of a patch's vertices.
  std::array<Eigen::Vector2f, 3> patch_uvs(const Baked& b) const {
    std::array<Eigen::Vector2f, 3> uv;
    for (int k = 0; k < 3; ++k) uv[k] = patch_uv(b.slot, b.rect, opt.texel_density, packer.page_px(), b.ref.px[k]);
    return uv;
  }

  // A stored frame leaves the window: list the faces it still owes a bake
  // (those with a pending view of it). Faces without a patch come first,
  // the tallest first (what the shelf packer wants); faces with one follow
  // in the order they lie in this frame's image, so the reads from it run
  // through memory in order.
  void start_leaving(StoredFrame& sf) {
    sf.leaving = true;
    struct Entry {
      bool fresh;
      double key;  // patch height, or the view's top row
      int id;
    };
    std::vector<Entry> e;
    for (int id : sf.viewers) {
      const Face& f = faces[id];
      const auto v = std::find_if(f.views.begin(), f.views.end(), [&](const TexView& v) { return v.seq == sf.seq; });
      if (v == f.views.end()) continue;
      if (f.blended == 0)
        e.push_back(
            {true, static_cast<double>(patch_rect(f.views.front().px, opt.texel_density, opt.texture_margin_px).h), id});
      else
        e.push_back({false, std::min({v->px[0].y(), v->px[1].y(), v->px[2].y()}), id});
    }
    std::stable_sort(e.begin(), e.end(), [](const Entry& a, const Entry& b) {
      return a.fresh != b.fresh ? a.fresh : (a.fresh ? a.key > b.key : a.key < b.key);
    });
    sf.bake.clear();
    for (const Entry& x : e) sf.bake.push_back(x.id);
    sf.next_bake = 0;
  }

  // Blends the views of leaving frames into their faces' patches, oldest
  // first, until `budget` texels are spent (the last face may overrun it); a
  // frame whose faces are all done leaves the store. Spreading the work over
  // frames keeps the per-frame time flat: the first frames of a sequence
  // own ~1000 patches.
  // With one_frame, stops after the first frame has left.
  void bake_leaving(double budget, bool one_frame = false) {
    while (!store.empty() && store.front().leaving) {
      StoredFrame& sf = store.front();
      std::vector<int> chunk;
      while (sf.next_bake < sf.bake.size() && budget > 0) {
        const int id = sf.bake[sf.next_bake++];
        const Face& f = faces[id];
        // The view may have been dropped for better ones since.
        if (!std::any_of(f.views.begin(), f.views.end(), [&](const TexView& v) { return v.seq == sf.seq; })) continue;
        if (std::find(chunk.begin(), chunk.end(), id) != chunk.end()) continue;
        budget -= bake_cost(f, sf.seq);
        chunk.push_back(id);
      }
      texture_faces(chunk, packer, opt.texture_enhanced() ? &pages_enhanced : nullptr,
                    opt.texture_raw() ? &pages_raw : nullptr,
                    [this, seq = sf.seq](int id, const Baked& b) {
                      Face& f = faces[id];
                      if (f.blended == 0) {
                        f.ref = b.ref;
                        f.rect = b.rect;
                        f.slot = b.slot;
                        f.uv = patch_uvs(b);
                      }
                      f.blended += b.views;
                      f.blend_w += b.weight;
                      f.views.erase(std::remove_if(f.views.begin(), f.views.end(),
                                                   [seq](const TexView& v) { return v.seq == seq; }),
                                    f.views.end());
                      if (f.views.empty()) f.views.shrink_to_fit();
                    },
                    nullptr, sf.seq, &cleared_enhanced, &cleared_raw);
      if (sf.next_bake < sf.bake.size()) return;  // budget spent
      store.pop_front();
      if (one_frame) return;
    }
  }

  void update_poses(const std::map<int, Pose>& poses) {
    for (const auto& [id, T] : poses) {
      auto it = anchors.find(id);
      if (it == anchors.end()) continue;
      if (!finite_pose(T)) throw Error(fmt::format("mapping: update_poses: anchor {} has a non-finite pose", id));
      // Unchanged (the pipeline passes every keyframe; local BA moves a
      // few): nothing to move, so the cost is that of the anchors that moved.
      if (it->second.T_world_anchor.matrix() == T.matrix()) continue;
      it->second.T_world_anchor = T;
      for (int v : it->second.vertices) vertices[v].p_world = T * vertices[v].p_anchor;
      for (int f : it->second.faces) reindex(f);
    }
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

  MappingFrameStats integrate(const MapperInput& input) {
    Stopwatch watch;
    const double cpu0 = thread_cpu_ms();
    MappingFrameStats st;
    st.frame = input.frame_index;
    st.stamp = input.stamp_s;
    check_image(input.color, CV_8UC3, camera, "colour", input.frame_index);
    check_image(input.depth_m, CV_32FC1, camera, "depth", input.frame_index);
    if (!input.color_raw.empty()) check_image(input.color_raw, CV_8UC3, camera, "raw colour", input.frame_index);
    if (!finite_pose(input.T_world_cam) || !finite_pose(input.T_world_anchor))
      throw Error(fmt::format("mapping: frame {}: non-finite pose", input.frame_index));
    // The frame's corner response and grey image (the refinement's too).
    const CornerImage corners = compute_corner_image(input.color, opt);
    // Pose refinement (MappingOptions::refine_poses): the given pose,
    // corrected as the previous frame was, is aligned to the window.
    MapperInput refined;
    if (opt.refine_poses) {
      refined = input;
      // The depth image is aligned, at its own pose when it has one; the
      // colour pose takes the same correction.
      const Pose given_depth = input.T_world_cam_depth ? *input.T_world_cam_depth : input.T_world_cam;
      const Pose predicted = correction * given_depth;
      PoseRefineOptions ro;
      ro.sigma_t_m = opt.refine_sigma_t_m;
      ro.sigma_r_rad = opt.refine_sigma_r_deg * M_PI / 180.0;
      const PoseRefineResult rr = refine_pose_to_model(window_model(predicted.translation()), input.depth_m, camera,
                                                       predicted, ro, corners.gray);
      correction = rr.T_world_cam * given_depth.inverse();
      refined.T_world_cam = correction * input.T_world_cam;
      if (input.T_world_cam_depth) refined.T_world_cam_depth = rr.T_world_cam;
      // With external poses each frame is its own anchor at its own pose.
      if (input.T_world_anchor.matrix() == input.T_world_cam.matrix()) refined.T_world_anchor = refined.T_world_cam;
      st.refine_points = rr.applied ? rr.points : 0;
      st.refine_mm = rr.applied ? 1000.0 * rr.correction_m : 0.0;
      st.refine_deg = rr.applied ? rr.correction_rad * 180.0 / M_PI : 0.0;
    }
    const MapperInput& in = opt.refine_poses ? refined : input;
    st.T_world_cam = in.T_world_cam;
    const cv::Mat& raw_img = in.color_raw.empty() ? in.color : in.color_raw;

    // The anchor: the newest pose of a known keyframe wins (moves its vertices).
    auto ait = anchors.find(in.anchor_id);
    if (ait == anchors.end()) {
      anchors[in.anchor_id].T_world_anchor = in.T_world_anchor;
    } else if (!ait->second.T_world_anchor.matrix().isApprox(in.T_world_anchor.matrix(), 1e-12)) {
      update_poses({{in.anchor_id, in.T_world_anchor}});
    }
    if (in.T_world_cam_depth && !finite_pose(*in.T_world_cam_depth))
      throw Error(fmt::format("mapping: frame {}: non-finite depth pose", in.frame_index));
    // Geometry (depth) and texture (colour) may be seen at different times.
    const bool split = in.T_world_cam_depth.has_value();
    const Pose T_world_camd = split ? *in.T_world_cam_depth : in.T_world_cam;
    const Pose T_cam_world = T_world_camd.inverse();
    const Pose T_camc_world = in.T_world_cam.inverse();
    const Pose T_camc_camd = T_camc_world * T_world_camd;
    const Pose T_anchor_world = in.T_world_anchor.inverse();
    const int seq = next_seq++;
    // Rolling shutter: every row at its own pose (both images; rows are raw rows).
    RollingShutter rs;
    rs.line_s = opt.rolling_shutter_line_s;
    rs.mid_row = 0.5 * camera.height();
    rs.height = camera.height();
    rs.omega_cam_rad_s = in.omega_cam_rad_s;
    rs.v_cam_m_s = in.v_cam_m_s;
    const bool rs_on = rs.active();
    const auto raw_row = [this](const Eigen::Vector3d& p) { return camera.project(p).y(); };
    // A point in a camera at its pose time -> in the camera of the row that sees it.
    const auto seen = [&](const Eigen::Vector3d& p) { return rs_on ? to_row_camera(rs, p, raw_row) : p; };

    const double sharp = opt.sharpness_weight > 0 ? std::pow(std::max(corners.sharpness, 1e-3), opt.sharpness_weight) : 1.0;
    const int W = camera.width(), H = camera.height();

    // 1. Project the window's vertices into this frame. Faces not seen for
    // N frames leave the window: they are final (their texture is baked
    // when their best view's image leaves the store) and, with revisits,
    // indexed; the final faces this frame's depth confirms come back.
    local.clear();
    window_faces.erase(std::remove_if(window_faces.begin(), window_faces.end(),
                                      [&](int f) {
                                        if (faces[f].last_seen_seq >= seq - opt.window_frames) return false;
                                        faces[f].in_window = false;
                                        faces[f].revisit_rebake = false;
                                        if (opt.revisit) index_final(f);
                                        return true;
                                      }),
                       window_faces.end());
    if (opt.revisit) st.revisited = revisit_final_faces(in.depth_m, T_world_camd, T_cam_world, seq);
    StoredFrame sf;
    sf.seq = seq;
    st.window_triangles = static_cast<int>(window_faces.size());
    const double border = opt.view_border_px;
    const double reach = opt.min_dist_to_projected_px;
    for (int f : window_faces)
      for (int k = 0; k < 3; ++k) {
        Vertex& v = vertices[faces[f].v[k]];
        if (v.mark == seq) continue;
        v.mark = seq;
        v.local = static_cast<int>(local.size());
        LocalVertex lv;
        lv.id = faces[f].v[k];
        lv.p_cam = T_cam_world * v.p_world;
        const Eigen::Vector3d p_row = seen(lv.p_cam);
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
          if (!split) {
            lv.p_cam_tex = lv.p_cam;
            lv.px_tex_undist = lv.px_undist;
            lv.in_view = lv.in_view && x >= border && y >= border && x <= W - 1 - border && y <= H - 1 - border;
          } else if (lv.in_view) {
            lv.p_cam_tex = T_camc_world * v.p_world;
            lv.in_view = false;
            const Eigen::Vector3d p_tex_row = seen(lv.p_cam_tex);
            if (lv.p_cam_tex.z() > 1e-6 && p_tex_row.z() > 1e-6) {
              lv.px_tex_undist = camera.project_undistorted(p_tex_row);
              const Eigen::Vector2d r = camera.project(p_tex_row);
              lv.in_view = r.x() >= border && r.y() >= border && r.x() <= W - 1 - border && r.y() <= H - 1 - border;
            }
          }
        }
        local.push_back(lv);
      }

    // Exposure: the gain of this frame against the map's colours.
    if (opt.exposure_compensation) {
      sf.gain_enhanced = exposure_gain(in.color, &Vertex::rgb_enhanced);
      sf.gain_raw = opt.texture_raw() ? exposure_gain(raw_img, &Vertex::rgb_raw) : 1.0;
    }

    // 2. Visible window faces: texture candidates, and binned for eq. 4.
    for (auto& b : bins) b.clear();
    std::vector<int> visible_faces;
    for (int f : window_faces) {
      Face& face = faces[f];
      const LocalVertex& a = local[vertices[face.v[0]].local];
      const LocalVertex& b = local[vertices[face.v[1]].local];
      const LocalVertex& c = local[vertices[face.v[2]].local];
      // A face partly in view still covers what it covers (eq. 4), and stays in the window.
      if (!(a.front && b.front && c.front) || !(a.in_image || b.in_image || c.in_image)) continue;
      face.last_seen_seq = seq;
      if (a.in_view && b.in_view && c.in_view) {
        TexView v;
        v.seq = seq;
        v.resolution = view_resolution({a.p_cam_tex, b.p_cam_tex, c.p_cam_tex});
        v.score = v.resolution < 0 ? -1 : v.resolution * sharp;
        v.px = {a.px_tex_undist, b.px_tex_undist, c.px_tex_undist};
        record_view(f, v, sf);
      }
      const int id = static_cast<int>(visible_faces.size());
      visible_faces.push_back(f);
      const double x0 = std::min({a.px_undist.x(), b.px_undist.x(), c.px_undist.x()});
      const double x1 = std::max({a.px_undist.x(), b.px_undist.x(), c.px_undist.x()});
      const double y0 = std::min({a.px_undist.y(), b.px_undist.y(), c.px_undist.y()});
      const double y1 = std::max({a.px_undist.y(), b.px_undist.y(), c.px_undist.y()});
      if (x1 - x0 > 4 * opt.lp_px || y1 - y0 > 4 * opt.lp_px) continue;  // seen very close: too big to bin
      for (int by = bin_y(y0); by <= bin_y(y1); ++by)
        for (int bx = bin_x(x0); bx <= bin_x(x1); ++bx) bins[static_cast<size_t>(by) * bins_nx + bx].push_back(id);
    }

    // 3. Sample new points away from the visible window vertices.
    std::vector<Eigen::Vector2d> occupied;
    std::vector<int> tri_local;  // local index of each Delaunay input point that is a window vertex
    std::vector<Eigen::Vector2d> pts2d;
    for (int i = 0; i < static_cast<int>(local.size()); ++i)
      if (local[i].visible) {
        occupied.push_back(local[i].px_raw);
        tri_local.push_back(i);
        pts2d.push_back(local[i].px_undist);
      }
    st.window_vertices = static_cast<int>(tri_local.size());
    const std::vector<Eigen::Vector2d> corners_px = select_corners(corners, occupied, opt);
    st.sampled = static_cast<int>(corners_px.size());
    struct NewPoint {
      Eigen::Vector2d px_raw, px_undist;
      Eigen::Vector3d p_cam;
      int vertex = -1;  // global id once used by a kept face
    };
    std::vector<NewPoint> fresh;
    fresh.reserve(corners_px.size());
    for (const Eigen::Vector2d& px : corners_px) {
      double d = 0;
      if (robust_depth(in.depth_m, px, opt, &d) != DepthVerdict::kOk) {
        ++st.rejected_depth;
        continue;
      }
      NewPoint np;
      np.px_raw = px;
      np.px_undist = camera.undistort_point(px);
      np.p_cam = camera.unproject_undistorted(np.px_undist, d);  // in the camera of its row
      if (rs_on) np.p_cam = rs.T_cam_camrow(px.y()) * np.p_cam;  // in the camera at the pose time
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
        ++st.rejected_plane;
        continue;
      }
      fresh.push_back(np);
      pts2d.push_back(np.px_undist);
    }
    st.new_points = static_cast<int>(fresh.size());

    // 4. Re-triangulate window vertices with the new points; keep the
    // triangles that use a new point and pass eq. 1-3.
    const int nw = static_cast<int>(tri_local.size());
    if (!fresh.empty()) {
      const std::vector<Eigen::Vector3i> tris = delaunay_triangulate(pts2d);
      for (const Eigen::Vector3i& t : tris) {
        if (t[0] < nw && t[1] < nw && t[2] < nw) {  // only old vertices: new only where it fills a gap
          if (!opt.fill_gaps) continue;
          const LocalVertex &la = local[tri_local[t[0]]], &lb = local[tri_local[t[1]]], &lc = local[tri_local[t[2]]];
          if (!(la.in_image && lb.in_image && lc.in_image)) continue;
          if (is_visible_face(la, lb, lc, visible_faces)) continue;  // most of them: an existing face
        }
        std::array<Eigen::Vector2d, 3> px;
        std::array<Eigen::Vector3d, 3> pc;
        for (int k = 0; k < 3; ++k) {
          px[k] = pts2d[t[k]];
          pc[k] = t[k] < nw ? local[tri_local[t[k]]].p_cam : fresh[t[k] - nw].p_cam;
        }
        switch (classify_triangle(px, pc, opt.lp_px, opt.lv_m, opt.grazing_d, opt.lv_rel)) {
          case TriangleVerdict::kRejected2d: ++st.rejected_2d; continue;
          case TriangleVerdict::kRejectedEdge3d: ++st.rejected_edge_3d; continue;
          case TriangleVerdict::kRejectedAngle: ++st.rejected_angle; continue;
          case TriangleVerdict::kKept: break;
        }
        if (overlaps_window_surface(px, pc, visible_faces)) {
          ++st.rejected_overlap;
          continue;
        }
        Eigen::Vector3i tri = t;
        // Counter-clockwise seen from this camera: the normal faces it.
        if ((pc[1] - pc[0]).cross(pc[2] - pc[0]).dot(pc[0]) > 0) {
          std::swap(tri[1], tri[2]);
          std::swap(px[1], px[2]);
          std::swap(pc[1], pc[2]);
        }
        Face face;
        for (int k = 0; k < 3; ++k) {
          const int i = tri[k];
          if (i < nw) {
            face.v[k] = local[tri_local[i]].id;
          } else {
            NewPoint& np = fresh[i - nw];
            if (np.vertex < 0) {
              Vertex v;
              v.p_world = T_world_camd * np.p_cam;
              v.p_anchor = T_anchor_world * v.p_world;
              v.anchor = in.anchor_id;
              const Eigen::Vector2d px_c = split ? camera.project(seen(T_camc_camd * np.p_cam)) : np.px_raw;
              v.rgb_enhanced = scaled(rgb_at(in.color, px_c), sf.gain_enhanced);
              v.rgb_raw = scaled(rgb_at(raw_img, px_c), sf.gain_raw);
              np.vertex = static_cast<int>(vertices.size());
              vertices.push_back(v);
              anchors[in.anchor_id].vertices.push_back(np.vertex);
            }
            face.v[k] = np.vertex;
          }
        }
        face.created_seq = face.last_seen_seq = seq;
        face.in_window = true;
        anchors[vertices[face.v[0]].anchor].faces.push_back(static_cast<int>(faces.size()));
        TexView view;
        view.seq = seq;
        if (split) {
          std::array<Eigen::Vector3d, 3> pt;
          for (int k = 0; k < 3; ++k) {
            pt[k] = T_camc_camd * pc[k];
            const Eigen::Vector3d q = seen(pt[k]);
            px[k] = pt[k].z() > 1e-6 && q.z() > 1e-6 ? camera.project_undistorted(q) : px[k];
          }
          view.resolution = view_resolution(pt);
        } else {
          view.resolution = view_resolution(pc);
        }
        view.score = view.resolution < 0 ? -1 : view.resolution * sharp;
        view.px = px;
        window_faces.push_back(static_cast<int>(faces.size()));
        faces.push_back(face);
        record_view(static_cast<int>(faces.size()) - 1, view, sf);
        ++st.kept;
      }
    }

    // 5. Depth fusion: a window vertex seen again, with a measured depth
    // near where it is predicted, moves to the running mean of its
    // observations (each on the ray that sees it), so the surface agrees with
    // all the frames that saw it rather than with the one that made it.
    if (opt.fuse_observations > 1) {
      MappingOptions dopt = opt;
      dopt.depth_window_radius_px = std::min(opt.depth_window_radius_px, 1);
      for (LocalVertex& lv : local) {
        if (!lv.in_image) continue;
        Vertex& v = vertices[lv.id];
        if (v.observations >= opt.fuse_observations) continue;
        const Eigen::Vector3d p_row = seen(lv.p_cam);
        double d = 0;
        if (p_row.z() <= 1e-6 || robust_depth(in.depth_m, lv.px_raw, dopt, &d) != DepthVerdict::kOk) continue;
        if (std::abs(d - p_row.z()) > opt.d_min_m + opt.d_min_rel * d) continue;
        Eigen::Vector3d q = p_row * (d / p_row.z());
        if (rs_on) q = rs.T_cam_camrow(lv.px_raw.y()) * q;
        const Eigen::Vector3d q_world = T_world_camd * q;
        const double w = 1.0 / (v.observations + 1);
        v.p_world = (1 - w) * v.p_world + w * q_world;
        v.p_anchor = anchors[v.anchor].T_world_anchor.inverse() * v.p_world;
        ++v.observations;
      }
    }

    // 6. Keep this frame's images while it may be a best view; bake the
    // patches of the image that leaves.
    if (opt.texture_enhanced()) sf.enhanced = in.color.clone();
    if (opt.texture_raw()) sf.raw = raw_img.clone();
    store.push_back(std::move(sf));
    int leaving = 0;
    for (size_t k = 0; k < store.size(); ++k) {
      if (static_cast<int>(store.size() - k) <= opt.window_frames) break;
      if (!store[k].leaving) start_leaving(store[k]);
      ++leaving;
    }
    // Too many frames waiting: the oldest ones are baked whole.
    for (; leaving > kMaxLeaving; --leaving) bake_leaving(std::numeric_limits<double>::infinity(), true);
    bake_leaving(opt.bake_texels_per_frame > 0 ? opt.bake_texels_per_frame : std::numeric_limits<double>::infinity());

    st.vertices = vertices.size();
    st.triangles = faces.size();
    st.time_ms = watch.elapsed_ms();
    st.cpu_ms = thread_cpu_ms() - cpu0;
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
    const bool textured = source == TextureSource::kEnhanced ? opt.texture_enhanced() : opt.texture_raw();
    if (!textured || faces.empty()) return m;
    m.face_uvs.resize(faces.size());
    m.face_page.resize(faces.size());
    std::vector<int> pending;
    for (size_t i = 0; i < faces.size(); ++i) {
      m.face_uvs[i] = faces[i].uv;
      m.face_page[i] = faces[i].slot.page;
      if (faces[i].pending()) pending.push_back(static_cast<int>(i));
    }
    clear_all_pages();
    std::vector<cv::Mat> pages = source == TextureSource::kEnhanced ? pages_enhanced : pages_raw;  // shallow
    AtlasPacker pk = packer;
    std::vector<bool> cloned;
    texture_faces(pending, pk, source == TextureSource::kEnhanced ? &pages : nullptr,
                  source == TextureSource::kRaw ? &pages : nullptr,
                  [&](int id, const Baked& b) {
                    m.face_uvs[id] = faces[id].blended > 0 ? faces[id].uv : patch_uvs(b);
                    m.face_page[id] = b.slot.page;
                  },
                  &cloned);
    m.pages = std::move(pages);
    return m;
  }
};

MeshMapper::MeshMapper(const PinholeCamera& camera, const MappingOptions& options)
    : impl_(std::make_unique<Impl>(camera, options)) {}
MeshMapper::~MeshMapper() = default;
MeshMapper::MeshMapper(MeshMapper&&) noexcept = default;
MeshMapper& MeshMapper::operator=(MeshMapper&&) noexcept = default;

MappingFrameStats MeshMapper::integrate(const MapperInput& input) { return impl_->integrate(input); }
void MeshMapper::update_poses(const std::map<int, Pose>& T_world_anchor) { impl_->update_poses(T_world_anchor); }
TexturedMesh MeshMapper::build_mesh(TextureSource source) const { return impl_->build_mesh(source); }
bool MeshMapper::has_texture(TextureSource source) const {
  return source == TextureSource::kEnhanced ? impl_->opt.texture_enhanced() : impl_->opt.texture_raw();
}
size_t MeshMapper::num_vertices() const { return impl_->vertices.size(); }
size_t MeshMapper::num_triangles() const { return impl_->faces.size(); }
const MappingOptions& MeshMapper::options() const { return impl_->opt; }
const PinholeCamera& MeshMapper::camera() const { return impl_->camera; }

}  // namespace seamesh
