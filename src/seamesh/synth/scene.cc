#include "seamesh/synth/scene.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace seamesh::synth {

namespace {

// Where the ray from `origin` along `dir` meets the plane z = 0, at most
// max_range metres away (then the point at max_range, dropped to the plane).
Eigen::Vector2d ground_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double max_range) {
  double t = max_range;
  if (dir.z() < -1e-9) t = std::min(t, -origin.z() / dir.z());
  const Eigen::Vector3d p = origin + t * dir;
  return p.head<2>();
}

}  // namespace

SynthScene build_scene(const SynthOptions& o, const CameraPath& path, const SeabedRelief& relief) {
  SynthScene scene;
  const PinholeCamera cam = o.camera();
  const double T = o.duration_s();

  // Extent: every view's rays at the image border and centre.
  const double range = 3.0 * o.max_depth_m;
  Eigen::Vector2d lo(1e18, 1e18), hi(-1e18, -1e18);
  const int samples = std::max(2, std::min(o.frames, 400));
  const double W = cam.width() - 1, H = cam.height() - 1;
  const Eigen::Vector2d px[9] = {{0, 0}, {W / 2, 0}, {W, 0}, {0, H / 2}, {W / 2, H / 2},
                                 {W, H / 2}, {0, H}, {W / 2, H}, {W, H}};
  for (int k = 0; k < samples; ++k) {
    const Pose Twc = path.T_world_cam(T * k / (samples - 1));
    for (const auto& p : px) {
      const Eigen::Vector3d dir = Twc.linear() * cam.unproject_undistorted(p, 1.0).normalized();
      const Eigen::Vector2d g = ground_hit(Twc.translation(), dir, range);
      lo = lo.cwiseMin(g);
      hi = hi.cwiseMax(g);
    }
    lo = lo.cwiseMin(Twc.translation().head<2>());
    hi = hi.cwiseMax(Twc.translation().head<2>());
  }
  const double margin = 1.5;
  scene.extent = {lo.x() - margin, lo.y() - margin, hi.x() + margin, hi.y() + margin};

  scene.mesh = build_seabed(relief, scene.extent, o);
  scene.seabed_faces = scene.mesh.faces.size();

  // A uniform seabed has nothing that would tell one place from another.
  if (o.seabed == "uniform") return scene;

  Rng rng(Rng::mix(o.seed ^ 0x0B1EC75ull));
  // Look-at point of the view at time t: where the optical axis meets the seabed plane.
  auto look_at = [&](double t) {
    const Pose Twc = path.T_world_cam(t);
    return ground_hit(Twc.translation(), Twc.linear().col(2), range);
  };
  auto inside = [&](const Eigen::Vector2d& p, double r) {
    return p.x() - r > scene.extent.x0 && p.x() + r < scene.extent.x1 && p.y() - r > scene.extent.y0 &&
           p.y() + r < scene.extent.y1;
  };
  struct Disc {
    Eigen::Vector2d c;
    double r;
  };
  std::vector<Disc> taken;
  auto free_at = [&](const Eigen::Vector2d& p, double r) {
    for (const auto& d : taken)
      if ((d.c - p).norm() < d.r + r + 0.25) return false;
    return inside(p, r);
  };

  // Markers along the first lap's view, so the loop sees them twice.
  const double lap_T = o.path == "loop" ? T / std::max(1.0, o.loop_laps) : T;
  static const char kLetters[] = "ACEFHKLMNPRTUVXYZ";
  const int n_letters = (int)sizeof(kLetters) - 1;
  const int letter0 = rng.index(n_letters);
  const bool box_first = rng.uniform() < 0.5;
  for (int j = 0; j < o.markers; ++j) {
    const bool box = (j % 2 == 0) == box_first;
    SynthMarker mk;
    mk.kind = box ? "box" : "plate";
    mk.label = fmt::format("{}{}", kLetters[(letter0 + 5 * j) % n_letters], 1 + rng.index(9));
    mk.code = fmt::format("{}{}{}", rng.index(10), rng.index(10), rng.index(10));
    const double w = box ? rng.uniform(0.45, 0.6) : rng.uniform(0.8, 1.0);
    const double h = box ? w : rng.uniform(0.55, 0.7);
    mk.top_width_m = w;
    mk.top_height_m = h;
    const double footprint = 0.5 * std::hypot(w, h);
    bool placed = false;
    for (int attempt = 0; attempt < 30 && !placed; ++attempt) {
      const double t = lap_T * (j + 0.5 + (attempt ? rng.uniform(-0.4, 0.4) : 0.0)) / std::max(1, o.markers);
      // Widening search: a short path's look-at points crowd together.
      const double spread = 0.4 + 0.08 * attempt;
      const Eigen::Vector2d c = look_at(t) + Eigen::Vector2d(rng.uniform(-spread, spread), rng.uniform(-spread, spread));
      if (!free_at(c, footprint)) continue;
      taken.push_back({c, footprint});
      placed = true;
      const double yaw = rng.uniform(0, 2 * M_PI);
      const Eigen::Vector3d right(std::cos(yaw), std::sin(yaw), 0);
      if (box) {
        // Upright box, 10 % of its height buried.
        mk.top_normal_world = Eigen::Vector3d::UnitZ();
        mk.top_center_world = Eigen::Vector3d(c.x(), c.y(), relief.height(c.x(), c.y()) + 0.9 * w);
      } else {
        // Plate lying on the local slope, 1 cm of its 4 cm sunk.
        double n[3];
        relief.normal(c.x(), c.y(), n);
        mk.top_normal_world = Eigen::Vector3d(n[0], n[1], n[2]);
        mk.top_center_world = Eigen::Vector3d(c.x(), c.y(), relief.height(c.x(), c.y()) + 0.03);
      }
      // In the printed face's plane (a plate's normal is tilted by the slope).
      mk.text_right_world = (right - right.dot(mk.top_normal_world) * mk.top_normal_world).normalized();
      Rng mrng = rng.fork(j);
      const TexturedMesh mm = make_marker(mk, box ? w : 0.04, mrng);
      append_mesh(scene.mesh, mm);
      scene.marker_faces += mm.faces.size();
      scene.markers.push_back(mk);
    }
  }

  // Rocks scattered around the viewed strip.
  for (int j = 0; j < o.rocks; ++j) {
    const double radius = 0.12 + 0.33 * std::pow(rng.uniform(), 1.8);
    for (int attempt = 0; attempt < 30; ++attempt) {
      const Eigen::Vector2d c = look_at(rng.uniform(0, T)) + 1.6 * Eigen::Vector2d(rng.normal(), rng.normal());
      if (!free_at(c, radius)) continue;
      taken.push_back({c, radius});
      Rng rrng = rng.fork(1000 + j);
      const TexturedMesh rock =
          make_rock(Eigen::Vector3d(c.x(), c.y(), relief.height(c.x(), c.y())), radius, rng.uniform(0, 2 * M_PI), rrng);
      append_mesh(scene.mesh, rock);
      scene.rock_faces += rock.faces.size();
      break;
    }
  }
  return scene;
}

}  // namespace seamesh::synth
