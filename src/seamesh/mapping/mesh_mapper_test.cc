#include "seamesh/mapping/mesh_mapper.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <filesystem>
#include <set>

#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"
#include "seamesh/mapping/synthetic_plane_test_util.h"
#include "seamesh/core/rolling_shutter.h"

namespace seamesh {
namespace {

using testutil::render_plane;
using testutil::translation;

MapperInput input_of(int i, const testutil::PlaneFrame& f, const Pose& T, int anchor = -2) {
  MapperInput in;
  in.frame_index = i;
  in.stamp_s = 0.033 * i;
  in.color = f.color;
  in.depth_m = f.depth_m;
  in.T_world_cam = T;
  in.anchor_id = anchor == -2 ? i : anchor;
  in.T_world_anchor = T;
  return in;
}

// Bilinear texel lookup with glTF's convention (texel centres at (i + 0.5) / size).
cv::Vec3d sample_page(const cv::Mat& page, const Eigen::Vector2f& uv) {
  const double x = uv.x() * page.cols - 0.5, y = uv.y() * page.rows - 0.5;
  const int x0 = std::clamp(static_cast<int>(std::floor(x)), 0, page.cols - 2);
  const int y0 = std::clamp(static_cast<int>(std::floor(y)), 0, page.rows - 2);
  const double ax = x - x0, ay = y - y0;
  cv::Vec3d out;
  for (int c = 0; c < 3; ++c)
    out[c] = (1 - ay) * ((1 - ax) * page.at<cv::Vec3b>(y0, x0)[c] + ax * page.at<cv::Vec3b>(y0, x0 + 1)[c]) +
             ay * ((1 - ax) * page.at<cv::Vec3b>(y0 + 1, x0)[c] + ax * page.at<cv::Vec3b>(y0 + 1, x0 + 1)[c]);
  return out;
}

// How many layers cover the plane z = const: the faces rasterised on a 2 mm
// grid of the plane (x, y), cells covered at all and more than once, within
// x in [x0, x1].
struct Cover {
  size_t cells = 0, multi = 0;
};
Cover plane_cover(const TexturedMesh& m, float x0 = -1e9f, float x1 = 1e9f) {
  const float cell = 0.002f;
  std::map<std::pair<int, int>, int> cover;
  for (const auto& f : m.faces) {
    const Eigen::Vector2f a = m.positions[f[0]].head<2>(), b = m.positions[f[1]].head<2>(), c = m.positions[f[2]].head<2>();
    const Eigen::Vector2f lo = a.cwiseMin(b).cwiseMin(c), hi = a.cwiseMax(b).cwiseMax(c);
    for (int y = static_cast<int>(std::ceil(lo.y() / cell)); y * cell <= hi.y(); ++y)
      for (int x = static_cast<int>(std::ceil(lo.x() / cell)); x * cell <= hi.x(); ++x) {
        const Eigen::Vector2f p(x * cell, y * cell);
        if (p.x() < x0 || p.x() > x1) continue;
        auto cross = [](Eigen::Vector2f u, Eigen::Vector2f v) { return u.x() * v.y() - u.y() * v.x(); };
        const float d1 = cross(b - a, p - a), d2 = cross(c - b, p - b), d3 = cross(a - c, p - c);
        const bool in = (d1 > 0 && d2 > 0 && d3 > 0) || (d1 < 0 && d2 < 0 && d3 < 0);
        if (in) ++cover[{x, y}];
      }
  }
  Cover out;
  out.cells = cover.size();
  for (const auto& [k, n] : cover) out.multi += n > 1;
  return out;
}

// Faces with an angle under min_deg (slivers), and those of them with an
// edge that no other face shares (on the mesh's border).
struct Slivers {
  int all = 0, border = 0;
};
Slivers count_slivers(const TexturedMesh& m, double min_deg) {
  std::map<std::pair<int, int>, int> edge_faces;
  const auto edge = [](int a, int b) { return std::make_pair(std::min(a, b), std::max(a, b)); };
  for (const auto& f : m.faces)
    for (int k = 0; k < 3; ++k) ++edge_faces[edge(f[k], f[(k + 1) % 3])];
  Slivers out;
  for (const auto& f : m.faces) {
    bool thin = false, border = false;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f u = m.positions[f[(k + 1) % 3]] - m.positions[f[k]];
      const Eigen::Vector3f w = m.positions[f[(k + 2) % 3]] - m.positions[f[k]];
      thin = thin || std::acos(u.normalized().dot(w.normalized())) * 180.0 / M_PI < min_deg - 0.01;
      border = border || edge_faces[edge(f[k], f[(k + 1) % 3])] < 2;
    }
    out.all += thin;
    out.border += thin && border;
  }
  return out;
}

// A camera that rolls as it moves over a plane 1 m away, 12 frames: each
// frame's Delaunay cuts the shared vertices differently and leaves thin gaps
// between the faces of different frames. Returns the mesh; *filled gets the
// faces that closed holes.
TexturedMesh map_rolling_plane(const PinholeCamera& cam, const MappingOptions& o, int* filled) {
  MeshMapper mapper(cam, o);
  *filled = 0;
  for (int i = 0; i < 12; ++i) {
    Pose T = translation(0.02 * i, 0.01 * i, 0);
    T.linear() = Eigen::AngleAxisd(0.06 * i, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    *filled += mapper.integrate(input_of(i, render_plane(cam, T, 1.0), T)).filled;
  }
  return mapper.build_mesh();
}

TEST(MeshMapper, SlidingWindowOnAPlaneMakesOneLayerWithoutDuplicates) {
  const PinholeCamera cam(640, 480, 520, 520, 319.5, 239.5);
  MappingOptions o;
  MeshMapper mapper(cam, o);
  size_t last_triangles = 0;
  for (int i = 0; i < 10; ++i) {
    const Pose T = translation(0.025 * i, 0.004 * i, 0);
    const auto st = mapper.integrate(input_of(i, render_plane(cam, T, 1.0), T));
    EXPECT_EQ(st.triangles, last_triangles + st.kept + st.filled);
    if (i == 0) {
      EXPECT_GT(st.kept, 200);
    }
    if (i > 0) {
      EXPECT_GT(st.window_vertices, 0) << "the window mesh was not projected";
    }
    last_triangles = st.triangles;
  }
  const TexturedMesh m = mapper.build_mesh();
  ASSERT_GT(m.num_faces(), 300u);
  EXPECT_TRUE(m.has_texture());
  std::set<std::array<int, 3>> seen;
  for (const auto& f : m.faces) {
    std::array<int, 3> k{f[0], f[1], f[2]};
    std::sort(k.begin(), k.end());
    EXPECT_TRUE(seen.insert(k).second) << "duplicate face";
    EXPECT_TRUE(f[0] != f[1] && f[1] != f[2] && f[0] != f[2]);
  }
  for (const auto& p : m.positions) EXPECT_NEAR(p.z(), 1.0, 1e-4);
  // Min distance rule: at 1 m and f = 520 the 10 px spacing is 19 mm.
  const double min_m = o.min_dist_to_projected_px / 520.0 * 0.95;
  int too_close = 0;
  for (size_t i = 0; i < m.positions.size(); ++i)
    for (size_t j = i + 1; j < m.positions.size(); ++j)
      if ((m.positions[i] - m.positions[j]).norm() < min_m) ++too_close;
  EXPECT_EQ(too_close, 0);
  // eq. 4: one layer.
  const Cover c = plane_cover(m);
  ASSERT_GT(c.cells, 10000u);
  EXPECT_LT(static_cast<double>(c.multi) / c.cells, 0.03) << c.multi << " of " << c.cells << " cells";
}

// A surface seen again after its faces left the window (a survey's
// overlapping swath, a loop): with revisits the final mesh comes back into
// the window and is extended, one layer; without, it is meshed a second time
// over itself.
TEST(MeshMapper, RevisitedSurfaceIsExtendedNotMeshedTwice) {
  const PinholeCamera cam(640, 480, 520, 520, 319.5, 239.5);
  for (bool revisit : {true, false}) {
    SCOPED_TRACE(revisit ? "revisit on" : "revisit off");
    MappingOptions o;
    o.revisit = revisit;
    MeshMapper mapper(cam, o);
    // Frames 0-9 over x in [0, 0.23], 10-39 four metres away (the first
    // faces leave the 25-frame window), 40-49 back over the first stretch.
    std::vector<int> kept(50, 0), back(50, 0);
    for (int i = 0; i < 50; ++i) {
      const double x = i < 10 ? 0.025 * i : (i < 40 ? 4.0 + 0.025 * (i - 10) : 0.025 * (i - 40));
      const Pose T = translation(x, 0.004 * (i % 10), 0);
      const MappingFrameStats st = mapper.integrate(input_of(i, render_plane(cam, T, 1.0), T));
      kept[i] = st.kept;
      back[i] = st.revisited;
    }
    int first = 0, second = 0;
    for (int i = 0; i < 10; ++i) first += kept[i];
    for (int i = 40; i < 50; ++i) second += kept[i];
    const TexturedMesh m = mapper.build_mesh();
    // The first stretch, as seen from x in [0, 0.23] at 1 m: x in [-0.55, 0.8].
    const Cover c = plane_cover(m, -0.55f, 0.8f);
    ASSERT_GT(c.cells, 50000u);
    const double multi = static_cast<double>(c.multi) / c.cells;
    if (revisit) {
      EXPECT_GT(back[40], 300) << "the first stretch's faces did not come back";
      EXPECT_EQ(back[20], 0) << "faces 4 m away came back";
      // A few percent: triangles that fill gaps along the old faces may
      // overlap them a little (MeshMapper's kOverlapHits).
      EXPECT_LT(multi, 0.07) << c.multi << " of " << c.cells << " cells covered twice";
      EXPECT_LT(second, first / 5) << "the second pass meshed the surface again";
      for (const auto& p : m.positions) EXPECT_NEAR(p.z(), 1.0, 1e-4);
    } else {
      for (int b : back) EXPECT_EQ(b, 0);
      EXPECT_GT(multi, 0.5) << "without revisits the second pass should make a second layer";
      EXPECT_GT(second, first / 2);
    }
  }
}

// A long dive's revisit (issue 19): a swath longer than the view, flown
// again backwards and half a frame step to the side, so the old mesh runs
// across every image border. The faces the return sees come back, the faces across the
// border included, so it adds almost nothing; the window holds what the
// return sees (about the first pass's count), and once the camera leaves
// again the revisited faces leave the window N frames later.
TEST(MeshMapper, RevisitedFacesLeaveTheWindowAndTheMeshDoesNotGrow) {
  const PinholeCamera cam(640, 480, 520, 520, 319.5, 239.5);
  MappingOptions o;
  MeshMapper mapper(cam, o);
  const int n = o.window_frames;
  // 60 frames along x in [0, 1.5] m, 30 at x = 4 m, 60 back along x in
  // [1.5, 0] at y = 1.25 cm, then 2n at x = 8 m (a place never seen).
  const int away1 = 60, back0 = 90, away2 = 150, end = away2 + 2 * n;
  std::vector<MappingFrameStats> st;
  for (int i = 0; i < end; ++i) {
    Pose T;
    if (i < away1) T = translation(0.025 * i, 0, 0);
    else if (i < back0) T = translation(4.0 + 0.025 * (i - away1), 0, 0);
    else if (i < away2) T = translation(0.025 * (away2 - 1 - i), 0.0125, 0);
    else T = translation(8.0 + 0.025 * (i - away2), 0, 0);
    st.push_back(mapper.integrate(input_of(i, render_plane(cam, T, 1.0), T)));
  }
  const auto window_max = [&st](int a, int b) {
    int m = 0;
    for (int i = a; i < b; ++i) m = std::max(m, st[static_cast<size_t>(i)].window_triangles);
    return m;
  };
  const size_t first_pass = st[away1 - 1].triangles;
  const size_t gained = st[away2 - 1].triangles - st[back0 - 1].triangles;
  EXPECT_GT(st[back0].revisited, 300) << "the swath's faces did not come back";
  EXPECT_LT(gained, first_pass / 25) << "the return meshed the swath again (" << first_pass << " faces first)";
  // The return sees what the first pass saw: one layer, not two.
  EXPECT_LE(window_max(back0 + n, away2), window_max(n, away1) * 11 / 10);
  // N frames after the last view of the swath only the new place's faces
  // are left: as many as after the first departure (to x = 4 m), made the
  // same way.
  EXPECT_LE(st[away2 + n + 1].window_triangles, st[away1 + n + 1].window_triangles * 11 / 10);
}

// Gap filling: a small lp_px leaves gaps in the first frame's mesh (eq. 1
// drops its longer triangles). Seen again from twice as far, those
// triangles are short enough, but all their vertices are window vertices,
// and the gaps are too narrow for new points (min_dist_to_projected_px):
// only gap filling closes them, in one layer.
TEST(MeshMapper, GapFillingClosesGapsBetweenWindowVertices) {
  const PinholeCamera cam(640, 480, 520, 520, 319.5, 239.5);
  std::array<Cover, 2> cover{};
  for (bool fill : {false, true}) {
    MappingOptions o;
    o.fill_gaps = fill;
    o.lp_px = 22;
    MeshMapper mapper(cam, o);
    mapper.integrate(input_of(0, render_plane(cam, Pose::Identity(), 1.0), Pose::Identity()));
    const Pose back = translation(0, 0, -1.0);
    mapper.integrate(input_of(1, render_plane(cam, back, 1.0), back));
    // The first frame's view: x in [-0.61, 0.61] at 1 m.
    cover[fill] = plane_cover(mapper.build_mesh(), -0.5f, 0.5f);
  }
  EXPECT_GT(cover[true].cells, cover[false].cells * 23 / 20)
      << cover[true].cells << " against " << cover[false].cells << " cells";
  EXPECT_LT(static_cast<double>(cover[true].multi) / cover[true].cells, 0.03);
}

// Mapping.close_holes_length_factor: with a short lp_px, eq. 1 drops the
// frame's longer Delaunay triangles and leaves holes inside the mesh that
// only a face as long can close; eq. 1 rejected those closing faces too, so
// the holes stayed (as holes where a Kinect's samples lacked depth do). By
// default a closing face up to twice eq. 1-2's bounds is kept where the
// depth lies on it: the holes close, on the plane and in one layer.
TEST(MeshMapper, CloseHolesClosesHolesLongerThanEq1WhereTheDepthLiesOnThem) {
  const PinholeCamera cam(640, 480, 520, 520, 319.5, 239.5);
  std::array<Cover, 2> cover{};
  std::array<int, 2> filled{};
  for (bool longer : {false, true}) {
    MappingOptions o;
    o.lp_px = 36;
    if (!longer) o.close_holes_length_factor = 1;
    MeshMapper mapper(cam, o);
    filled[longer] = mapper.integrate(input_of(0, render_plane(cam, Pose::Identity(), 1.0), Pose::Identity())).filled;
    const TexturedMesh m = mapper.build_mesh();
    for (const auto& p : m.positions) EXPECT_NEAR(p.z(), 1.0, 1e-4);
    cover[longer] = plane_cover(m, -0.5f, 0.5f);
  }
  EXPECT_GT(filled[true], filled[false]) << filled[true] << " against " << filled[false];
  EXPECT_GT(cover[true].cells, cover[false].cells * 21 / 20)
      << cover[true].cells << " against " << cover[false].cells << " cells";
  EXPECT_LE(cover[true].multi, cover[false].multi + cover[true].cells / 200);
}

// Hole closing: the gaps between the frames of a rolling camera
// (map_rolling_plane); close_holes closes them, in one layer and on the plane.
TEST(MeshMapper, CloseHolesClosesTheGapsBetweenFramesInOneLayer) {
  const PinholeCamera cam(640, 480, 520, 520, 319.5, 239.5);
  std::array<Cover, 2> cover{};
  std::array<int, 2> filled{};
  for (bool close : {false, true}) {
    MappingOptions o;
    o.close_holes = close;
    const TexturedMesh m = map_rolling_plane(cam, o, &filled[close]);
    for (const auto& p : m.positions) EXPECT_NEAR(p.z(), 1.0, 1e-4);
    // No slivers (Mapping.min_angle_deg) on the border: the frames' own faces
    // have none, and a closing face is thin only where it closes a crack
    // whole (Mapping.close_holes_slivers), with faces on all its sides.
    const Slivers thin = count_slivers(m, o.min_angle_deg);
    EXPECT_EQ(thin.border, 0) << thin.all << " slivers";
    if (!close) {
      EXPECT_EQ(thin.all, 0);
    }
    // Seen by every frame: x in [-0.3, 0.5] at 1 m (y is the helper's band).
    cover[close] = plane_cover(m, -0.3f, 0.5f);
  }
  EXPECT_EQ(filled[false], 0);
  EXPECT_GT(filled[true], 0);
  EXPECT_GT(cover[true].cells, cover[false].cells) << cover[true].cells << " against " << cover[false].cells;
  // The closing faces cover nothing twice (the rolling frames' own faces
  // overlap a little at their borders, with or without).
  EXPECT_LE(cover[true].multi, cover[false].multi + cover[true].cells / 200)
      << cover[true].multi << " of " << cover[true].cells << " cells covered twice; without: " << cover[false].multi
      << " of " << cover[false].cells;
}

// Mapping.close_holes_slivers: the same rolling camera. The cracks that the
// sliver rule leaves can be closed only by thin faces; with the option,
// close_holes closes more of the plane, still on it and covering nothing
// twice beyond what the frames' own faces double.
TEST(MeshMapper, CloseHolesSliversClosesTheCracksTheSliverRuleLeaves) {
  const PinholeCamera cam(640, 480, 520, 520, 319.5, 239.5);
  std::array<Cover, 2> cover{};
  std::array<int, 2> filled{};
  for (bool slivers : {false, true}) {
    MappingOptions o;
    o.close_holes_slivers = slivers;
    const TexturedMesh m = map_rolling_plane(cam, o, &filled[slivers]);
    for (const auto& p : m.positions) EXPECT_NEAR(p.z(), 1.0, 1e-4);
    cover[slivers] = plane_cover(m, -0.3f, 0.5f);
    // A sliver closes a crack whole: none lies on the border.
    const Slivers thin = count_slivers(m, o.min_angle_deg);
    EXPECT_EQ(thin.border, 0) << thin.all << " slivers";
    if (slivers) {
      EXPECT_GT(thin.all, 0);
    } else {
      EXPECT_EQ(thin.all, 0);
    }
  }
  EXPECT_GT(filled[true], filled[false]) << filled[true] << " against " << filled[false];
  EXPECT_GT(cover[true].cells, cover[false].cells) << cover[true].cells << " against " << cover[false].cells;
  EXPECT_LE(cover[true].multi, cover[false].multi + cover[true].cells / 200)
      << cover[true].multi << " of " << cover[true].cells << " cells covered twice; without: " << cover[false].multi
      << " of " << cover[false].cells;
}

// The corners of a plane mesh's border (on the plane z = const, seen along z)
// that are convex on the open side and narrower than max_deg: the tips of
// wedge-shaped gaps that run in from the border.
int narrow_border_corners(const TexturedMesh& m, double max_deg) {
  // Directed edges with each face counter-clockwise in x-y; an edge whose
  // reverse no face has is a border edge, open on the right of a -> b, so
  // b -> a has the open side on its left.
  std::set<std::pair<int, int>> directed;
  for (const auto& f : m.faces) {
    std::array<int, 3> v{static_cast<int>(f[0]), static_cast<int>(f[1]), static_cast<int>(f[2])};
    const Eigen::Vector2f a = m.positions[v[0]].head<2>(), b = m.positions[v[1]].head<2>(),
                          c = m.positions[v[2]].head<2>();
    if ((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x() < 0) std::swap(v[1], v[2]);
    for (int k = 0; k < 3; ++k) directed.insert({v[k], v[(k + 1) % 3]});
  }
  std::map<int, std::vector<int>> next, prev;
  for (const auto& [a, b] : directed)
    if (!directed.count({b, a})) {
      next[b].push_back(a);
      prev[a].push_back(b);
    }
  int narrow = 0;
  for (const auto& [b, out] : next) {
    const auto in = prev.find(b);
    if (out.size() != 1 || in == prev.end() || in->second.size() != 1) continue;
    const Eigen::Vector2f u = m.positions[in->second[0]].head<2>() - m.positions[b].head<2>();
    const Eigen::Vector2f w = m.positions[out[0]].head<2>() - m.positions[b].head<2>();
    const float cross = u.x() * w.y() - u.y() * w.x();
    const double deg = std::acos(std::clamp(u.normalized().dot(w.normalized()), -1.0f, 1.0f)) * 180.0 / M_PI;
    narrow += cross < 0 && deg < max_deg;
  }
  return narrow;
}

// A plate 0.2 m in front of a plane: the seabed behind a rock. Holes at
// the plate's edge are occlusion, not gaps: no closing face joins the plate
// to the plane behind it.
TEST(MeshMapper, CloseHolesLeavesOcclusionEdgesOpen) {
  const PinholeCamera cam(640, 480, 520, 520, 319.5, 239.5);
  MappingOptions o;
  o.gftt_max_points = 2000;  // the plate's corners are weaker (further magnified): sample them too
  MeshMapper mapper(cam, o);
  int filled = 0;
  for (int i = 0; i < 12; ++i) {
    const Pose T = translation(0.03 * i, 0.005 * i, 0);
    testutil::PlaneFrame f = render_plane(cam, T, 1.0);
    const testutil::PlaneFrame plate = render_plane(cam, T, 0.8);
    for (int v = 0; v < cam.height(); ++v)
      for (int u = 0; u < cam.width(); ++u) {
        const Eigen::Vector3d p = T * cam.unproject(Eigen::Vector2d(u, v), plate.depth_m.at<float>(v, u));
        if (std::abs(p.x() - 0.15) < 0.12 && std::abs(p.y()) < 0.12) {
          f.depth_m.at<float>(v, u) = plate.depth_m.at<float>(v, u);
          f.color.at<cv::Vec3b>(v, u) = plate.color.at<cv::Vec3b>(v, u);
        }
      }
    filled += mapper.integrate(input_of(i, f, T)).filled;
  }
  const TexturedMesh m = mapper.build_mesh();
  int on_plate = 0, on_plane = 0, joined = 0;
  for (const auto& face : m.faces) {
    int plate_vertices = 0;
    for (int k = 0; k < 3; ++k) plate_vertices += m.positions[face[k]].z() < 0.9f;
    on_plate += plate_vertices == 3;
    on_plane += plate_vertices == 0;
    joined += plate_vertices == 1 || plate_vertices == 2;
  }
  int plate_vertices = 0;
  for (const auto& p : m.positions) plate_vertices += p.z() < 0.9f;
  EXPECT_GT(on_plate, 20) << plate_vertices << " vertices on the plate, " << m.positions.size() << " in all";
  EXPECT_GT(on_plane, 300);
  EXPECT_GT(filled, 0);
  EXPECT_EQ(joined, 0) << "faces join the plate to the plane behind it";
}

// A box on the seabed seen obliquely from a camera that moves across it:
// world seabed z = 1.5, box x in [-0.2, 0.2], y in [1.0, 1.4], top z = 1.2;
// the camera at the origin looks 40 degrees off the vertical towards +y, so
// the top's edge at y = 1.4 is a silhouette against the seabed behind it.
testutil::PlaneFrame render_box(const PinholeCamera& cam, const Pose& T) {
  testutil::PlaneFrame f;
  f.color = cv::Mat(cam.height(), cam.width(), CV_8UC3, cv::Scalar::all(0));
  f.depth_m = cv::Mat(cam.height(), cam.width(), CV_32F, cv::Scalar::all(std::nan("")));
  const Eigen::Vector3d lo(-0.2, 1.0, 1.2), hi(0.2, 1.4, 1.5), o = T.translation();
  for (int v = 0; v < cam.height(); ++v)
    for (int u = 0; u < cam.width(); ++u) {
      const Eigen::Vector3d ray_cam = cam.unproject(Eigen::Vector2d(u, v), 1.0);  // z = 1: s is the depth
      const Eigen::Vector3d r = T.rotation() * ray_cam;
      double s = (1.5 - o.z()) / r.z();  // the seabed
      // The box (slabs): entry distance and the axis it enters by.
      double t0 = 0, t1 = s;
      int axis = -1;
      for (int k = 0; k < 3; ++k) {
        double a = (lo[k] - o[k]) / r[k], b = (hi[k] - o[k]) / r[k];
        if (a > b) std::swap(a, b);
        if (a > t0) {
          t0 = a;
          axis = k;
        }
        t1 = std::min(t1, b);
      }
      const bool box = axis >= 0 && t0 <= t1 && t0 < s - 1e-9;
      if (box) s = t0;
      const Eigen::Vector3d p = o + s * r;
      // The top flat yellow (a marker's print background: no corners, so the
      // strongest response near its edge is on the edge); the seabed and the
      // sides textured.
      if (box && axis == 2)
        f.color.at<cv::Vec3b>(v, u) = cv::Vec3b(0, 200, 230);
      else
        f.color.at<cv::Vec3b>(v, u) = box ? testutil::plane_texture(axis == 0 ? p.y() : p.x(), p.z())
                                          : testutil::plane_texture(p.x(), p.y());
      f.depth_m.at<float>(v, u) = static_cast<float>(s);
    }
  return f;
}

// The share of the box top's strip y in [y0, y1] (x within 2 cm of the
// sides left out: those are silhouettes too) that faces lying on the top
// (all three vertices within 1 cm of z = 1.2) cover, on a 2 mm grid.
double box_top_cover(const TexturedMesh& m, float y0, float y1) {
  const float cell = 0.002f, x0 = -0.18f, x1 = 0.18f;
  const auto cross = [](Eigen::Vector2f u, Eigen::Vector2f w) { return u.x() * w.y() - u.y() * w.x(); };
  std::set<std::pair<int, int>> covered;
  for (const auto& f : m.faces) {
    bool on_top = true;
    for (int k = 0; k < 3; ++k) on_top = on_top && std::abs(m.positions[f[k]].z() - 1.2f) < 0.01f;
    if (!on_top) continue;
    const Eigen::Vector2f a = m.positions[f[0]].head<2>(), b = m.positions[f[1]].head<2>();
    const Eigen::Vector2f c = m.positions[f[2]].head<2>();
    const Eigen::Vector2f lo = a.cwiseMin(b).cwiseMin(c), hi = a.cwiseMax(b).cwiseMax(c);
    for (int y = static_cast<int>(std::ceil(std::max(lo.y(), y0) / cell)); y * cell <= std::min(hi.y(), y1); ++y)
      for (int x = static_cast<int>(std::ceil(std::max(lo.x(), x0) / cell)); x * cell <= std::min(hi.x(), x1); ++x) {
        const Eigen::Vector2f p(x * cell, y * cell);
        const float d1 = cross(b - a, p - a), d2 = cross(c - b, p - b), d3 = cross(a - c, p - c);
        if ((d1 >= 0 && d2 >= 0 && d3 >= 0) || (d1 <= 0 && d2 <= 0 && d3 <= 0)) covered.insert({x, y});
      }
  }
  const int nx = static_cast<int>(std::floor(x1 / cell)) - static_cast<int>(std::ceil(x0 / cell)) + 1;
  const int ny = static_cast<int>(std::floor(y1 / cell)) - static_cast<int>(std::ceil(y0 / cell)) + 1;
  return static_cast<double>(covered.size()) / (nx * ny);
}

// Mapping.sample_silhouettes: the box top is meshed up to its far edge (the
// silhouette), at the top's depth, and no face joins that edge to the
// seabed behind it. Without, the top stops several centimetres short: the
// cells along the edge have their strongest response on the textured seabed
// or on the edge itself, whose depth window spans both surfaces.
TEST(MeshMapper, BoxTopIsMeshedUpToItsSilhouetteEdge) {
  const PinholeCamera cam(640, 480, 520, 520, 319.5, 239.5);
  std::array<double, 2> strip{}, top{};
  for (bool silhouettes : {false, true}) {
    MappingOptions o;
    o.sample_silhouettes = silhouettes;
    MeshMapper mapper(cam, o);
    for (int i = 0; i < 12; ++i) {
      Pose T = translation(-0.15 + 0.025 * i, 0.0, 0.0);
      T.linear() = Eigen::AngleAxisd(-40.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
      mapper.integrate(input_of(i, render_box(cam, T), T));
    }
    const TexturedMesh m = mapper.build_mesh();
    strip[silhouettes] = box_top_cover(m, 1.36f, 1.39f);
    top[silhouettes] = box_top_cover(m, 1.03f, 1.39f);
    int joined = 0;
    for (const auto& f : m.faces) {
      int edge = 0, seabed = 0;
      for (int k = 0; k < 3; ++k) {
        edge += m.positions[f[k]].z() < 1.21f && m.positions[f[k]].y() > 1.37f;
        seabed += m.positions[f[k]].z() > 1.49f;
      }
      joined += edge > 0 && seabed > 0;
    }
    EXPECT_EQ(joined, 0) << "faces join the top's far edge to the seabed behind it";
    for (const auto& p : m.positions)
      if (p.y() > 1.37f && p.y() < 1.4f && std::abs(p.x()) < 0.2f) {
        EXPECT_LT(std::abs(p.z() - 1.2f), 0.01f) << p.transpose();
      }
  }
  EXPECT_GT(strip[true], 0.8) << "without: " << strip[false];
  EXPECT_GT(top[true], 0.9) << "without: " << top[false];
  EXPECT_LT(strip[false], 0.2);  // the gap the option closes
}

// Mapping.close_notches_angle_deg: the box on the seabed, seen obliquely.
// The seabed's border (the image's edge, and the silhouette of the box)
// keeps wedge-shaped gaps that open onto it, which close_holes never sees
// as cycles; the notch faces zip them: more of the seabed is covered, in
// one layer and on it, with fewer narrow corners left on its border, no
// sliver on the border, and no face joins the box to the seabed.
TEST(MeshMapper, CloseNotchesZipsTheWedgesThatOpenOntoTheBorder) {
  const PinholeCamera cam(640, 480, 520, 520, 319.5, 239.5);
  std::array<Cover, 2> cover{};
  std::array<int, 2> filled{}, narrow{};
  for (bool notches : {false, true}) {
    MappingOptions o;
    if (!notches) o.close_notches_angle_deg = 0;
    MeshMapper mapper(cam, o);
    for (int i = 0; i < 12; ++i) {
      Pose T = translation(-0.15 + 0.025 * i, 0.0, 0.0);
      T.linear() = Eigen::AngleAxisd(-40.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
      filled[notches] += mapper.integrate(input_of(i, render_box(cam, T), T)).filled;
    }
    const TexturedMesh m = mapper.build_mesh();
    EXPECT_EQ(count_slivers(m, o.min_angle_deg).border, 0);
    TexturedMesh seabed = m;
    seabed.faces.clear();
    int joined = 0;
    for (const auto& f : m.faces) {
      int on_seabed = 0, on_top = 0;
      for (int k = 0; k < 3; ++k) {
        on_seabed += m.positions[f[k]].z() > 1.49f;
        on_top += m.positions[f[k]].z() < 1.21f;
      }
      if (on_seabed == 3) seabed.faces.push_back(f);
      joined += on_seabed > 0 && on_top > 0;
    }
    EXPECT_EQ(joined, 0) << "faces join the box top to the seabed";
    cover[notches] = plane_cover(seabed);
    narrow[notches] = narrow_border_corners(seabed, 45.0);
  }
  EXPECT_GT(filled[true], filled[false]) << filled[true] << " against " << filled[false];
  // At least 1 % more of the seabed (2 mm cells).
  EXPECT_GT(cover[true].cells, cover[false].cells * 101 / 100)
      << cover[true].cells << " against " << cover[false].cells << " cells";
  EXPECT_LE(cover[true].multi, cover[false].multi + cover[true].cells / 200)
      << cover[true].multi << " of " << cover[true].cells << " cells covered twice; without: " << cover[false].multi
      << " of " << cover[false].cells;
  EXPECT_LT(narrow[true], narrow[false]) << narrow[true] << " narrow border corners against " << narrow[false];
  std::printf("without / with notches: filled %d / %d, seabed cells %zu / %zu, narrow corners %d / %d\n", filled[false],
              filled[true], cover[false].cells, cover[true].cells, narrow[false], narrow[true]);
}

// One frame at z = 1.1 m, three far away (its faces leave the window), then
// the first view again with the surface moved by dz: the frame's stats, the
// first frame's face count, and the mesh after.
struct MovedRevisit {
  MappingFrameStats st;
  size_t n0 = 0;
  TexturedMesh mesh;
};
MovedRevisit revisit_moved_surface(double dz, bool correct) {
  const PinholeCamera cam(640, 480, 520, 520, 319.5, 239.5);
  MappingOptions o;
  o.window_frames = 2;
  o.revisit_correct = correct;
  MeshMapper mapper(cam, o);
  const Pose T0 = Pose::Identity();
  mapper.integrate(input_of(0, render_plane(cam, T0, 1.1), T0));
  MovedRevisit r;
  r.n0 = mapper.num_triangles();
  for (int i = 1; i <= 3; ++i) {
    const Pose T = translation(10.0 * i, 0, 0);
    mapper.integrate(input_of(i, render_plane(cam, T, 1.1), T));
  }
  r.st = mapper.integrate(input_of(4, render_plane(cam, T0, 1.1 + dz), T0));
  r.mesh = mapper.build_mesh();
  return r;
}

// The share of the mesh's vertices near the first view (|x| < 1 m) that
// lie within 5 mm of the plane z.
double share_on_plane(const TexturedMesh& m, double z) {
  int near = 0, on = 0;
  for (const Eigen::Vector3f& p : m.positions) {
    if (std::abs(p.x()) >= 1.0f) continue;
    ++near;
    on += std::abs(p.z() - z) < 0.005;
  }
  return near > 0 ? static_cast<double>(on) / near : 0.0;
}

// Final faces come back only where the depth confirms them, within the
// sensor's noise and the pose error: without Mapping.revisit_correct, after
// the surface (or the pose) moved by 4 or 8 cm, within the same 0.2 m voxels,
// they stay final and the view is meshed anew; 4 cm is within eq. 4's d_min
// (5.3 cm there), the tolerance the revisit test had before, which brought
// such faces back. Moved by 1 cm, or not at all, they come back.
TEST(MeshMapper, RevisitNeedsTheDepthToConfirmTheFinalFaces) {
  for (double dz : {0.04, 0.08}) {
    const MovedRevisit moved = revisit_moved_surface(dz, false);
    EXPECT_EQ(moved.st.revisited, 0) << "moved by " << dz << " m";
    EXPECT_GT(moved.st.kept, static_cast<int>(moved.n0) / 2) << "moved by " << dz << " m";
  }
  for (bool correct : {false, true})
    for (double dz : {0.0, 0.01}) {
      const MovedRevisit same = revisit_moved_surface(dz, correct);
      EXPECT_GE(same.st.revisited, static_cast<int>(same.n0) * 9 / 10) << "moved by " << dz << " m";
    }
}

// With Mapping.revisit_correct faces off the new depth by more
// than the noise but within d_min come back and follow it: after the
// surface moved by 4 cm they are back, their vertices lie on the moved
// surface, and the frame adds no more faces than a revisit of a surface
// moved within the noise. Beyond d_min (8 cm) they stay final and the view
// is meshed anew.
TEST(MeshMapper, RevisitCorrectsFacesOffTheNewDepth) {
  const MovedRevisit moved = revisit_moved_surface(0.04, true);
  EXPECT_GE(moved.st.revisited, static_cast<int>(moved.n0) * 9 / 10);
  EXPECT_GT(share_on_plane(moved.mesh, 1.14), 0.9);
  // As many new faces as a revisit of a surface within the noise (1 cm) makes.
  const MovedRevisit near = revisit_moved_surface(0.01, true);
  EXPECT_LE(moved.st.kept, near.st.kept + static_cast<int>(moved.n0) / 20);
  const MovedRevisit far = revisit_moved_surface(0.08, true);
  EXPECT_EQ(far.st.revisited, 0);
  EXPECT_GT(far.st.kept, static_cast<int>(far.n0) / 2);
}

// The index of final faces follows update_poses: an anchor moved 50 m
// brings its faces back where the camera now sees them.
TEST(MeshMapper, RevisitFindsFacesWhereUpdatePosesMovedThem) {
  const PinholeCamera cam(640, 480, 520, 520, 319.5, 239.5);
  std::array<int, 2> revisited{};
  std::array<double, 2> multi{};
  size_t n0 = 0;
  for (bool revisit : {true, false}) {
    MappingOptions o;
    o.window_frames = 2;
    o.revisit = revisit;
    MeshMapper mapper(cam, o);
    const Pose T0 = Pose::Identity();
    mapper.integrate(input_of(0, render_plane(cam, T0, 1.0), T0, 0));
    n0 = mapper.num_triangles();
    ASSERT_GT(n0, 200u);
    // Three frames far away: anchor 0's faces leave the window.
    for (int i = 1; i <= 3; ++i) {
      const Pose T = translation(10.0 * i, 0, 0);
      EXPECT_EQ(mapper.integrate(input_of(i, render_plane(cam, T, 1.0), T, i)).revisited, 0);
    }
    // Anchor 0 was really at x = 50 m (a loop closure, say).
    mapper.update_poses({{0, translation(50.0, 0, 0)}});
    const Pose T = translation(50.0, 0, 0);
    const MappingFrameStats st = mapper.integrate(input_of(4, render_plane(cam, T, 1.0), T, 4));
    revisited[revisit] = st.revisited;
    // The view of x = 50 m at 1 m: x in [49.4, 50.6].
    const Cover c = plane_cover(mapper.build_mesh(), 49.4f, 50.6f);
    multi[revisit] = static_cast<double>(c.multi) / std::max<size_t>(c.cells, 1);
  }
  EXPECT_GE(revisited[true], static_cast<int>(n0) * 9 / 10);
  EXPECT_EQ(revisited[false], 0);
  // Without revisits the view is meshed again over the moved faces; with
  // them it stays one layer.
  EXPECT_GT(multi[false], 0.5);
  EXPECT_LT(multi[true], 0.07) << "the moved faces were meshed again";
}

TEST(MeshMapper, Eq4KeepsOnlyPointsOffTheWindowSurface) {
  const PinholeCamera cam(640, 480, 520, 520, 319.5, 239.5);
  MappingOptions o;
  o.gftt_max_points = 5000;  // the first frame samples everything it can
  {  // Same view, surface moved by 5 mm (< d_min): nothing new.
    MeshMapper mapper(cam, o);
    mapper.integrate(input_of(0, render_plane(cam, Pose::Identity(), 1.0), Pose::Identity()));
    const auto st = mapper.integrate(input_of(1, render_plane(cam, Pose::Identity(), 1.005), Pose::Identity()));
    EXPECT_GT(st.window_vertices, 200);
    EXPECT_GT(st.rejected_plane, 0);
    EXPECT_LT(st.kept, 25);  // gap fills at the mesh border only
  }
  {  // Surface 20 cm behind (> d_min): sampled again inside the projected mesh
     // (its triangles join old and new points across 20 cm: eq. 2 drops them).
    MeshMapper mapper(cam, o);
    mapper.integrate(input_of(0, render_plane(cam, Pose::Identity(), 1.0), Pose::Identity()));
    const auto st = mapper.integrate(input_of(1, render_plane(cam, Pose::Identity(), 1.2), Pose::Identity()));
    EXPECT_GT(st.window_vertices, 200);
    EXPECT_EQ(st.rejected_plane, 0);
    EXPECT_GT(st.new_points, 100);
    EXPECT_GT(st.rejected_edge_3d, 100);
  }
  {  // Surface 20 cm in front: the window mesh is hidden behind it, a new layer is made.
    MeshMapper mapper(cam, o);
    mapper.integrate(input_of(0, render_plane(cam, Pose::Identity(), 1.0), Pose::Identity()));
    const auto st = mapper.integrate(input_of(1, render_plane(cam, Pose::Identity(), 0.8), Pose::Identity()));
    EXPECT_LT(st.window_vertices, 50);
    EXPECT_EQ(st.rejected_plane, 0);
    EXPECT_GT(st.kept, 300);
  }
}

TEST(MeshMapper, UpdatePosesMovesVerticesWithTheirAnchor) {
  const PinholeCamera cam(640, 480, 520, 520, 319.5, 239.5);
  MeshMapper mapper(cam, MappingOptions());
  const Pose T0 = Pose::Identity(), T1 = translation(0.3, 0, 0);
  mapper.integrate(input_of(0, render_plane(cam, T0, 1.0), T0, 0));
  const size_t n0 = mapper.num_vertices();
  mapper.integrate(input_of(1, render_plane(cam, T1, 1.0), T1, 1));
  const TexturedMesh before = mapper.build_mesh();
  ASSERT_GT(before.num_vertices(), n0);
  // Anchor 1 is corrected: rotated 5 degrees about y and shifted.
  Pose T1_new = T1;
  T1_new.linear() = Eigen::AngleAxisd(5 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T1_new.translation() += Eigen::Vector3d(0.01, -0.02, 0.03);
  mapper.update_poses({{1, T1_new}, {99, Pose::Identity()}});
  const TexturedMesh after = mapper.build_mesh();
  ASSERT_EQ(after.num_vertices(), before.num_vertices());
  const Pose delta = T1_new * T1.inverse();
  for (size_t i = 0; i < after.num_vertices(); ++i) {
    const Eigen::Vector3d b = before.positions[i].cast<double>(), a = after.positions[i].cast<double>();
    const Eigen::Vector3d want = i < n0 ? b : Eigen::Vector3d(delta * b);
    EXPECT_LT((a - want).norm(), 1e-5) << "vertex " << i;
  }
  EXPECT_EQ(after.num_faces(), before.num_faces());
}

TEST(MeshMapper, TextureUvsSampleTheRightColours) {
  // Distorted camera: the texture must be consistent with the undistorted
  // geometry. The raw texture is the inverted image, kept with "both".
  // Also with patch copies spread thinly over frames (a small per-frame
  // budget): the same texture, and the unused atlas area is black (gutters
  // left unfilled, so that the lazily cleared rows are seen).
  const PinholeCamera cam = testutil::tum_fr1_camera();
  for (const double budget : {0.0, 3000.0}) {
  SCOPED_TRACE(budget);
  MappingOptions o;
  o.atlas_fill_gutters = false;
  o.texture_source = "both";
  o.window_frames = 2;  // most triangles leave the window and are final
  o.bake_texels_per_frame = budget;
  MeshMapper mapper(cam, o);
  for (int i = 0; i < 4; ++i) {
    const Pose T = translation(0.03 * i, 0, 0.02 * i);
    const auto f = render_plane(cam, T, 1.2);
    MapperInput in = input_of(i, f, T);
    in.color_raw = cv::Scalar::all(255) - f.color;
    mapper.integrate(in);
  }
  for (TextureSource src : {TextureSource::kEnhanced, TextureSource::kRaw}) {
    const TexturedMesh m = mapper.build_mesh(src);
    ASSERT_TRUE(m.has_texture());
    ASSERT_GT(m.num_faces(), 200u);
    std::vector<double> err;
    for (size_t i = 0; i < m.num_faces(); ++i) {
      const auto& f = m.faces[i];
      for (const Eigen::Vector3f& w : {Eigen::Vector3f(1 / 3.f, 1 / 3.f, 1 / 3.f), Eigen::Vector3f(0.6f, 0.2f, 0.2f),
                                      Eigen::Vector3f(0.1f, 0.1f, 0.8f)}) {
        const Eigen::Vector3f p = w[0] * m.positions[f[0]] + w[1] * m.positions[f[1]] + w[2] * m.positions[f[2]];
        const Eigen::Vector2f uv = w[0] * m.face_uvs[i][0] + w[1] * m.face_uvs[i][1] + w[2] * m.face_uvs[i][2];
        cv::Vec3b want = testutil::plane_texture(p.x(), p.y());
        if (src == TextureSource::kRaw) want = cv::Vec3b(255 - want[0], 255 - want[1], 255 - want[2]);
        const cv::Vec3d got = sample_page(m.pages[m.face_page[i]], uv);
        for (int c = 0; c < 3; ++c) err.push_back(std::abs(got[c] - want[c]));
      }
    }
    std::sort(err.begin(), err.end());
    EXPECT_LT(err[err.size() / 2], 4.0) << "median colour error";
    EXPECT_LT(err[err.size() * 95 / 100], 15.0) << "95th percentile colour error";
    // The packer fills pages top-down: the bottom rows of the last page are unused.
    const cv::Mat& last = m.pages.back();
    EXPECT_EQ(cv::countNonZero(last.rowRange(last.rows - 8, last.rows).reshape(1)), 0);
  }
  }
}

// A long pass over new ground fills many atlas pages: those the window no
// longer touches become final, leave memory (into files, or encoded bytes
// without a folder) and still texture the mesh with the right colours.
TEST(MeshMapper, FinalAtlasPagesLeaveMemoryAndKeepTheirTexture) {
  const PinholeCamera cam = testutil::tum_fr1_camera();
  const std::string dir = testing::make_temp_dir("atlas_spill");
  for (const bool to_disk : {true, false}) {
    SCOPED_TRACE(to_disk ? "files" : "bytes");
    MappingOptions o;
    o.texture_source = "both";
    o.window_frames = 3;
    o.atlas_page_px = 512;
    o.atlas_format = "png";
    MeshMapper mapper(cam, o);
    if (to_disk) mapper.set_atlas_spill_dir(dir);
    size_t most_in_memory = 0;
    const int frames = to_disk ? 80 : 30;
    for (int i = 0; i < frames; ++i) {
      const Pose T = translation(0.04 * i, 0, 0);
      const auto f = render_plane(cam, T, 1.2);
      MapperInput in = input_of(i, f, T);
      in.color_raw = cv::Scalar::all(255) - f.color;
      mapper.integrate(in);
      most_in_memory = std::max(most_in_memory, mapper.atlas_pages() - mapper.final_atlas_pages());
    }
    // About one page per 4 frames here; those in memory are the ones written
    // in the last window_frames + a few frames.
    ASSERT_GT(mapper.atlas_pages(), to_disk ? 16u : 6u);
    EXPECT_GT(mapper.final_atlas_pages(), mapper.atlas_pages() / 2);
    EXPECT_LE(most_in_memory, 6u) << "pages in memory must follow the window, not the map; pages "
                                  << mapper.atlas_pages();
    if (to_disk) {
      EXPECT_TRUE(std::filesystem::exists(dir + "/atlas_enhanced_0.png"));
      EXPECT_TRUE(std::filesystem::exists(dir + "/atlas_raw_0.png"));
    }
    for (TextureSource src : {TextureSource::kEnhanced, TextureSource::kRaw}) {
      const TexturedMesh m = mapper.build_mesh(src);
      ASSERT_TRUE(m.has_texture());
      ASSERT_EQ(m.encoded_pages.size(), m.pages.size());
      EXPECT_TRUE(m.pages[0].empty());
      EXPECT_FALSE(m.encoded_pages[0].empty());
      std::vector<cv::Mat> pages;
      for (size_t k = 0; k < m.pages.size(); ++k) pages.push_back(page_image(m, k));
      std::vector<double> err;
      for (size_t i = 0; i < m.num_faces(); ++i) {
        const auto& fc = m.faces[i];
        const Eigen::Vector3f p = (m.positions[fc[0]] + m.positions[fc[1]] + m.positions[fc[2]]) / 3.f;
        const Eigen::Vector2f uv = (m.face_uvs[i][0] + m.face_uvs[i][1] + m.face_uvs[i][2]) / 3.f;
        cv::Vec3b want = testutil::plane_texture(p.x(), p.y());
        if (src == TextureSource::kRaw) want = cv::Vec3b(255 - want[0], 255 - want[1], 255 - want[2]);
        const cv::Vec3d got = sample_page(pages[m.face_page[i]], uv);
        for (int c = 0; c < 3; ++c) err.push_back(std::abs(got[c] - want[c]));
      }
      std::sort(err.begin(), err.end());
      EXPECT_LT(err[err.size() / 2], 4.0) << "median colour error";
      EXPECT_LT(err[err.size() * 95 / 100], 15.0) << "95th percentile colour error";
    }
  }
}

// How well a mesh of the textured plane z = plane_z matches it: the 90th
// percentile of the vertices' distance to the plane (m) and the median
// colour error of the face centres against the plane's texture.
void plane_mesh_errors(const TexturedMesh& m, double plane_z, double* plane_err_m, double* colour_err) {
  std::vector<double> dz, err;
  for (const auto& p : m.positions) dz.push_back(std::abs(p.z() - plane_z));
  for (size_t i = 0; i < m.num_faces(); ++i) {
    const auto& f = m.faces[i];
    const Eigen::Vector3f p = (m.positions[f[0]] + m.positions[f[1]] + m.positions[f[2]]) / 3.f;
    const Eigen::Vector2f uv = (m.face_uvs[i][0] + m.face_uvs[i][1] + m.face_uvs[i][2]) / 3.f;
    const cv::Vec3b want = testutil::plane_texture(p.x(), p.y());
    const cv::Vec3d got = sample_page(m.pages[m.face_page[i]], uv);
    for (int c = 0; c < 3; ++c) err.push_back(std::abs(got[c] - want[c]));
  }
  std::sort(dz.begin(), dz.end());
  std::sort(err.begin(), err.end());
  *plane_err_m = dz[dz.size() * 9 / 10];
  *colour_err = err[err.size() / 2];
}

TEST(MeshMapper, DepthIsBackProjectedAtTheDepthPoseAndTexturedAtTheColourPose) {
  // Colour and depth seen from poses 1.5 degrees apart (a sensor that
  // captures them at different times during a rotation): with
  // T_world_cam_depth the mesh lies on the plane and its texture is right;
  // taking the two as simultaneous bends the mesh off the plane.
  const PinholeCamera cam = testutil::tum_fr1_camera();
  const double plane_z = 1.2;
  auto rot_y = [](double deg, const Pose& T) {
    Pose R = Pose::Identity();
    R.linear() = Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
    return T * R;
  };
  auto run = [&](bool split, double* plane_err_m, double* colour_err) {
    MappingOptions o;
    o.window_frames = 2;
    MeshMapper mapper(cam, o);
    for (int i = 0; i < 3; ++i) {
      const Pose Tc = translation(0.03 * i, 0, 0);
      const Pose Td = rot_y(1.5, Tc);
      MapperInput in = input_of(i, render_plane(cam, Tc, plane_z), Tc);
      in.depth_m = render_plane(cam, Td, plane_z).depth_m;
      if (split) in.T_world_cam_depth = Td;
      mapper.integrate(in);
    }
    const TexturedMesh m = mapper.build_mesh();
    ASSERT_GT(m.num_faces(), 200u);
    plane_mesh_errors(m, plane_z, plane_err_m, colour_err);
  };
  double dz_split = 0, col_split = 0, dz_same = 0, col_same = 0;
  run(true, &dz_split, &col_split);
  run(false, &dz_same, &col_same);
  EXPECT_LT(dz_split, 0.002) << "90th percentile distance to the plane, m";
  EXPECT_LT(col_split, 4.0) << "median colour error";
  EXPECT_GT(dz_same, 3 * dz_split) << "the test does not tell the two apart";
}

// A plane seen by a rolling-shutter camera: row v exposed at the pose
// T_world_cam * T_cam_camrow(v) (raw rows, full camera model).
testutil::PlaneFrame render_plane_rolling(const PinholeCamera& cam, const Pose& T_world_cam, const RollingShutter& rs,
                                          double plane_z) {
  testutil::PlaneFrame f;
  f.color = cv::Mat(cam.height(), cam.width(), CV_8UC3, cv::Scalar::all(0));
  f.depth_m = cv::Mat(cam.height(), cam.width(), CV_32F, cv::Scalar::all(std::nan("")));
  for (int v = 0; v < cam.height(); ++v) {
    const Pose T = T_world_cam * rs.T_cam_camrow(v);
    const Eigen::Matrix3d R = T.rotation();
    const Eigen::Vector3d o = T.translation();
    for (int u = 0; u < cam.width(); ++u) {
      const Eigen::Vector3d ray_w = R * cam.unproject(Eigen::Vector2d(u, v), 1.0);
      if (std::abs(ray_w.z()) < 1e-9) continue;
      const double t = (plane_z - o.z()) / ray_w.z();
      if (t <= 0) continue;
      const Eigen::Vector3d p = o + t * ray_w;
      f.color.at<cv::Vec3b>(v, u) = testutil::plane_texture(p.x(), p.y());
      f.depth_m.at<float>(v, u) = static_cast<float>(t);
    }
  }
  return f;
}

TEST(MeshMapper, RollingShutterRowsAreBackProjectedAndTexturedAtTheirOwnPose) {
  // 70 deg/s and 0.2 m/s, 3e-5 s/row (the TUM Kinect): the top and bottom
  // rows are 14 ms and ~1 degree apart. With the rolling shutter modelled
  // the mesh lies on the plane and its texture is right; taken as a global
  // shutter it does not.
  const PinholeCamera cam = testutil::tum_fr1_camera();
  const double plane_z = 1.2;
  RollingShutter rs;
  rs.line_s = 3e-5;
  rs.mid_row = 0.5 * cam.height();
  rs.height = cam.height();
  rs.omega_cam_rad_s = Eigen::Vector3d(0.6, 1.0, 0.3);
  rs.v_cam_m_s = Eigen::Vector3d(0.2, 0.0, 0.05);
  auto run = [&](bool model, double* plane_err_m, double* colour_err) {
    MappingOptions o;
    o.window_frames = 3;
    o.rolling_shutter_line_s = model ? rs.line_s : 0.0;
    MeshMapper mapper(cam, o);
    for (int i = 0; i < 4; ++i) {
      Pose T = translation(0.02 * i, 0, 0);
      T.linear() = Eigen::AngleAxisd(0.02 * i, rs.omega_cam_rad_s.normalized()).toRotationMatrix();
      MapperInput in = input_of(i, render_plane_rolling(cam, T, rs, plane_z), T);
      in.omega_cam_rad_s = rs.omega_cam_rad_s;
      in.v_cam_m_s = rs.v_cam_m_s;
      mapper.integrate(in);
    }
    const TexturedMesh m = mapper.build_mesh();
    ASSERT_GT(m.num_faces(), 200u);
    plane_mesh_errors(m, plane_z, plane_err_m, colour_err);
  };
  double dz_rs = 0, col_rs = 0, dz_gs = 0, col_gs = 0;
  run(true, &dz_rs, &col_rs);
  run(false, &dz_gs, &col_gs);
  EXPECT_LT(dz_rs, 0.002) << "90th percentile distance to the plane, m";
  EXPECT_LT(col_rs, 4.0) << "median colour error";
  EXPECT_GT(dz_gs, 3 * dz_rs) << "the test does not tell the two apart";
  EXPECT_GT(col_gs, col_rs);
}

TEST(MeshMapper, DepthFusionAveragesRepeatedObservations) {
  // Every frame's depth is 1 cm too far or too near, alternately (a sensor's
  // frame-to-frame depth noise): a vertex made by one frame is 1 cm off; one
  // that fuses its next observations lands near the true plane.
  const PinholeCamera cam(640, 480, 520, 520, 319.5, 239.5);
  auto run = [&](int fuse) {
    MappingOptions o;
    o.fuse_observations = fuse;
    MeshMapper mapper(cam, o);
    for (int i = 0; i < 12; ++i) {
      const Pose T = translation(0.01 * i, 0.003 * i, 0);
      testutil::PlaneFrame f = render_plane(cam, T, 1.0);
      f.depth_m += (i % 2 == 0 ? 0.01 : -0.01);
      mapper.integrate(input_of(i, f, T));
    }
    const TexturedMesh m = mapper.build_mesh();
    std::vector<double> dz;
    for (const auto& p : m.positions) dz.push_back(std::abs(p.z() - 1.0));
    std::sort(dz.begin(), dz.end());
    return dz[dz.size() / 2];
  };
  const double off = run(1), on = run(6);
  EXPECT_NEAR(off, 0.01, 1e-3);
  EXPECT_LT(on, 0.004) << "median distance to the plane with fusion, m";
}

// Frames of the plane z = 1 seen by a camera sliding across it, each image
// with its own noise (4x4 pixel blocks, so bilinear sampling keeps it) and
// exposure gain[i % gain.size()]; mapped with `o`. Returns the median colour
// error of the face centres against the plane's texture.
double noisy_plane_colour_error(const MappingOptions& o, double noise_sigma, const std::vector<double>& gain) {
  const PinholeCamera cam(640, 480, 520, 520, 319.5, 239.5);
  MeshMapper mapper(cam, o);
  cv::theRNG().state = 11;
  for (int i = 0; i < 10; ++i) {
    const Pose T = translation(0.008 * i, 0.002 * i, 0);
    testutil::PlaneFrame f = render_plane(cam, T, 1.0);
    cv::Mat noise4(cam.height() / 4, cam.width() / 4, CV_32FC3), noise, c;
    cv::randn(noise4, 0, noise_sigma);
    cv::resize(noise4, noise, f.color.size(), 0, 0, cv::INTER_NEAREST);
    f.color.convertTo(c, CV_32FC3);
    cv::Mat(c + noise).convertTo(f.color, CV_8UC3, gain[static_cast<size_t>(i) % gain.size()]);
    mapper.integrate(input_of(i, f, T));
  }
  double plane_err = 0, colour_err = 0;
  plane_mesh_errors(mapper.build_mesh(), 1.0, &plane_err, &colour_err);
  return colour_err;
}

TEST(MeshMapper, MultiViewTextureAveragesNoisyFrames) {
  // Every frame has its own image noise: a texel from one view carries all
  // of it; the weighted mean of four views about half.
  MappingOptions one, four;
  one.texture_views = 1;
  four.texture_views = 4;
  const double e1 = noisy_plane_colour_error(one, 16.0, {1.0});
  const double e4 = noisy_plane_colour_error(four, 16.0, {1.0});
  EXPECT_GT(e1, 6.0);
  EXPECT_LT(e4, 0.75 * e1) << "median colour error, 4 views blended vs 1";
}

TEST(MeshMapper, ExposureCompensationRemovesAFramesGain) {
  // Auto-exposure: every other frame is 0.7x as bright. Blending views of
  // both exposures gives textures 10-15% too dark; with compensation each frame
  // is scaled back to the map's (the first frame's) exposure.
  // (Sharpness left out of the view score: a darker frame is also less
  // sharp by |Laplacian|, and would seldom be picked.)
  MappingOptions plain;
  plain.texture_views = 6;
  plain.sharpness_weight = 0;
  MappingOptions comp = plain;
  comp.exposure_compensation = true;
  const double e_plain = noisy_plane_colour_error(plain, 0.0, {1.0, 0.7});
  const double e_comp = noisy_plane_colour_error(comp, 0.0, {1.0, 0.7});
  EXPECT_GT(e_plain, 8.0);
  EXPECT_LT(e_comp, 0.5 * e_plain) << "median colour error with and without exposure compensation";
}

// A loop over a plane: a first pass over x in [0, 0.23], a transit 4 m
// away (the first faces leave the window), and a second pass over the
// first stretch whose poses have drifted (8 cm and 2 degrees), anchored to
// their own keyframes: the revisit does not confirm the old faces, and a
// second, offset sheet is laid. The loop closure then corrects the second
// pass's anchors onto the truth (both sheets on z = 1) and the merge keeps
// one: no double surface, no hole, and the mapper goes on.
struct LoopOverPlane {
  PinholeCamera cam{640, 480, 520, 520, 319.5, 239.5};
  MappingOptions opt;
  std::unique_ptr<MeshMapper> mapper;
  std::map<int, Pose> truth;  // anchor -> its true pose
  std::vector<int> drifted;   // the anchors of the second pass
  Pose drift = Pose::Identity();

  static Pose pose_of(int i) {
    const double x = i < 10 ? 0.025 * i : (i < 40 ? 4.0 + 0.025 * (i - 10) : 0.025 * (i - 40));
    return translation(x, 0.004 * (i % 10), 0);
  }

  void run(int frames = 50) {
    mapper = std::make_unique<MeshMapper>(cam, opt);
    drift = Eigen::AngleAxisd(2.0 * M_PI / 180.0, Eigen::Vector3d(0.3, 1, 0).normalized());
    drift.translation() = Eigen::Vector3d(0.05, -0.03, 0.08);
    for (int i = 0; i < frames; ++i) {
      const Pose T = pose_of(i);
      const Pose T_est = i >= 40 ? Pose(drift * T) : T;
      MapperInput in = input_of(i, render_plane(cam, T, 1.0), T_est);
      mapper->integrate(in);
      truth[i] = T;
      if (i >= 40) drifted.push_back(i);
    }
  }
  void close_loop() {
    std::map<int, Pose> corrected;
    for (int a : drifted) corrected[a] = truth[a];
    mapper->update_poses(corrected);
  }
};

// Checks a mesh's faces and atlas refer to what exists.
void expect_consistent(const TexturedMesh& m) {
  for (const auto& f : m.faces)
    for (int k = 0; k < 3; ++k) {
      ASSERT_GE(f[k], 0);
      ASSERT_LT(static_cast<size_t>(f[k]), m.positions.size());
    }
  ASSERT_TRUE(m.has_texture());
  ASSERT_EQ(m.face_page.size(), m.faces.size());
  size_t untextured = 0;
  for (size_t i = 0; i < m.faces.size(); ++i) {
    ASSERT_GE(m.face_page[i], -1);
    if (m.face_page[i] < 0) {  // never seen whole: vertex colours
      ++untextured;
      continue;
    }
    ASSERT_LT(static_cast<size_t>(m.face_page[i]), m.pages.size());
    for (const auto& uv : m.face_uvs[i]) {
      ASSERT_TRUE(uv.allFinite());
      ASSERT_GE(uv.minCoeff(), 0.0f);
      ASSERT_LE(uv.maxCoeff(), 1.0f);
    }
  }
  EXPECT_LT(untextured, m.faces.size() / 20);
  std::vector<bool> used(m.positions.size(), false);
  for (const auto& f : m.faces)
    for (int k = 0; k < 3; ++k) used[static_cast<size_t>(f[k])] = true;
  EXPECT_EQ(std::count(used.begin(), used.end(), false), 0) << "vertices of no face";
}

TEST(MeshMapper, LoopClosureMergesTheSurfaceLaidTwice) {
  LoopOverPlane loop;
  loop.run();
  // Before the correction the second sheet lies off the plane.
  const TexturedMesh drifted = loop.mapper->build_mesh();
  size_t off = 0;
  for (const auto& p : drifted.positions) off += std::abs(p.z() - 1.0f) > 0.03f;
  ASSERT_GT(off, drifted.positions.size() / 4) << "the drift did not lay a second sheet";

  loop.close_loop();
  const TexturedMesh doubled = loop.mapper->build_mesh();
  for (const auto& p : doubled.positions) ASSERT_NEAR(p.z(), 1.0, 1e-4) << "update_poses left a vertex off the plane";
  // The first stretch, as seen from x in [0, 0.23] at 1 m: x in [-0.55, 0.8].
  const Cover before = plane_cover(doubled, -0.55f, 0.8f);
  ASSERT_GT(before.cells, 50000u);
  const double multi_before = static_cast<double>(before.multi) / before.cells;
  EXPECT_GT(multi_before, 0.5) << "the second pass should have laid a second layer";

  const size_t n_before = loop.mapper->num_triangles();
  const SurfaceMergeStats st = loop.mapper->merge_duplicate_surfaces(loop.drifted);
  EXPECT_GT(st.faces_removed, 100);
  EXPECT_GT(st.faces_retextured, 0);
  EXPECT_GE(st.faces_duplicated, st.faces_removed);
  // The faces 4 m away are not looked at.
  EXPECT_LT(static_cast<size_t>(st.faces_checked), n_before);
  EXPECT_EQ(loop.mapper->num_triangles(), n_before - static_cast<size_t>(st.faces_removed));

  const TexturedMesh merged = loop.mapper->build_mesh();
  expect_consistent(merged);
  EXPECT_EQ(merged.num_faces(), loop.mapper->num_triangles());
  const Cover after = plane_cover(merged, -0.55f, 0.8f);
  const double multi_after = static_cast<double>(after.multi) / after.cells;
  // A band where the sheets meet may stay doubled; the revisit test allows 7%.
  EXPECT_LT(multi_after, 0.07) << after.multi << " of " << after.cells << " cells covered twice";
  EXPECT_GT(static_cast<double>(after.cells), 0.99 * before.cells) << "the merge opened a hole";

  // A second merge finds nothing left to remove.
  EXPECT_EQ(loop.mapper->merge_duplicate_surfaces({}).faces_removed, 0);

  // The mapper goes on over the merged surface, with true poses.
  for (int i = 50; i < 60; ++i) {
    const Pose T = translation(0.3 + 0.025 * (i - 50), 0.01, 0);
    const MappingFrameStats fs = loop.mapper->integrate(input_of(i, render_plane(loop.cam, T, 1.0), T));
    EXPECT_EQ(fs.triangles, loop.mapper->num_triangles());
  }
  const TexturedMesh later = loop.mapper->build_mesh();
  expect_consistent(later);
  const Cover c = plane_cover(later, -0.55f, 0.8f);
  EXPECT_LT(static_cast<double>(c.multi) / c.cells, 0.08);
  for (const auto& p : later.positions) EXPECT_NEAR(p.z(), 1.0, 1e-3);
}

// Without the moved anchors' ids (consider every face) the merge does the same.
TEST(MeshMapper, MergeOfAllFacesMatchesMergeNearTheMovedAnchors) {
  std::array<int, 2> removed{};
  for (bool all : {false, true}) {
    LoopOverPlane loop;
    loop.run();
    loop.close_loop();
    removed[all] = loop.mapper->merge_duplicate_surfaces(all ? std::vector<int>{} : loop.drifted).faces_removed;
  }
  EXPECT_GT(removed[false], 100);
  // The sheets are ranked by the area-weighted score of the faces looked
  // at, so the two sets may differ by a few faces at a sheet's border.
  EXPECT_NEAR(removed[false], removed[true], 0.01 * removed[true]);
}

// update_poses moves a face in the index of final faces when any of its
// vertices' anchors moves, not only its first vertex's: faces of the first
// frame that the second frame's vertices extend move with both anchors.
TEST(MeshMapper, UpdatePosesMovesEveryFaceOfAMovedAnchorInTheIndex) {
  const PinholeCamera cam(640, 480, 520, 520, 319.5, 239.5);
  MappingOptions o;
  o.window_frames = 2;
  MeshMapper mapper(cam, o);
  // Two anchors over one plane, their faces joined at the seam.
  for (int i = 0; i < 2; ++i) {
    const Pose T = translation(0.2 * i, 0, 0);
    mapper.integrate(input_of(i, render_plane(cam, T, 1.0), T, i));
  }
  const size_t n0 = mapper.num_triangles();
  for (int i = 2; i <= 4; ++i) {
    const Pose T = translation(10.0 * i, 0, 0);
    mapper.integrate(input_of(i, render_plane(cam, T, 1.0), T, i));
  }
  // Both anchors were really 50 m further.
  mapper.update_poses({{0, translation(50.0, 0, 0)}, {1, translation(50.2, 0, 0)}});
  int back = 0;
  for (int i = 5; i < 7; ++i) {
    const Pose T = translation(50.0 + 0.2 * (i - 5), 0, 0);
    back += mapper.integrate(input_of(i, render_plane(cam, T, 1.0), T, i)).revisited;
  }
  EXPECT_GE(back, static_cast<int>(n0) * 9 / 10);
}

TEST(MeshMapper, BadFramesAreErrorsNamingTheFrame) {
  const PinholeCamera cam(640, 480, 520, 520, 319.5, 239.5);
  MeshMapper mapper(cam, MappingOptions());
  MapperInput in;
  in.frame_index = 7;
  in.color = cv::Mat(240, 320, CV_8UC3, cv::Scalar::all(0));
  in.depth_m = cv::Mat(480, 640, CV_32F, cv::Scalar::all(1));
  try {
    mapper.integrate(in);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame 7"), std::string::npos);
  }
  in.color = cv::Mat(480, 640, CV_8UC3, cv::Scalar::all(0));
  in.T_world_cam.translation().x() = std::nan("");
  EXPECT_THROW(mapper.integrate(in), Error);
}

}  // namespace
}  // namespace seamesh
