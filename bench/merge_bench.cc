// merge_bench: the mesh after a loop closure. Maps a dataset that comes
// back over its start (e.g. `seamesh synth --out D --frames 900 --path
// loop`) with its ground-truth poses perturbed by a drift that grows
// linearly along the sequence to --drift-m metres and --drift-deg degrees
// (a heading error about the world's z axis, which synth makes vertical,
// and a position error; each frame its own anchor, as `seamesh map` does), then corrects every
// anchor onto the ground truth (update_poses, as a loop closure would) and
// merges the surfaces laid twice. Prints the cost of both, and the share of
// the mesh's area that is doubled (a face whose centroid lies within 3 cm
// of another face of similar normal, along its normal) before and after
// the merge, with the same share for the map made with the ground truth
// itself as the floor; and the median depth error of views rendered at
// revisited frames (within --revisit-m of a camera position --revisit-gap
// frames or more earlier) and at the others.
//
//   merge_bench DATASET [--settings FILE] [--drift-m 0.3] [--drift-deg 3] [--every 10] [--keep score|older]
#include <fmt/format.h>

#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <iostream>
#include <unordered_map>

#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/core/settings.h"
#include "seamesh/core/stats.h"
#include "seamesh/io/dataset.h"
#include "seamesh/mapping/map_eval.h"
#include "seamesh/mapping/offline_mapping.h"

using namespace seamesh;

namespace {

// The share of the mesh's area whose face centroids another face covers
// (no shared vertex, normals within 30 degrees, within tol_m of its plane,
// inside it along its normal).
double doubled_share(const TexturedMesh& m, double tol_m = 0.03) {
  const double cell = 0.1;
  const auto key = [&](const Eigen::Vector3d& p) {
    const auto c = [&](double x) { return static_cast<int64_t>(std::floor(x / cell)) & 0x1FFFFF; };
    return c(p.x()) | (c(p.y()) << 21) | (c(p.z()) << 42);
  };
  const size_t n = m.faces.size();
  std::vector<Eigen::Vector3d> a(n), b(n), c(n), nrm(n), cen(n);
  std::vector<double> area(n);
  std::unordered_map<int64_t, std::vector<int>> grid;
  for (size_t i = 0; i < n; ++i) {
    a[i] = m.positions[m.faces[i][0]].cast<double>();
    b[i] = m.positions[m.faces[i][1]].cast<double>();
    c[i] = m.positions[m.faces[i][2]].cast<double>();
    const Eigen::Vector3d x = (b[i] - a[i]).cross(c[i] - a[i]);
    area[i] = 0.5 * x.norm();
    nrm[i] = area[i] > 0 ? Eigen::Vector3d(x.normalized()) : Eigen::Vector3d::Zero();
    cen[i] = (a[i] + b[i] + c[i]) / 3.0;
    // Listed in every cell its bounding box touches.
    const Eigen::Vector3d lo = a[i].cwiseMin(b[i]).cwiseMin(c[i]), hi = a[i].cwiseMax(b[i]).cwiseMax(c[i]);
    for (double z = std::floor(lo.z() / cell) * cell; z <= hi.z(); z += cell)
      for (double y = std::floor(lo.y() / cell) * cell; y <= hi.y(); y += cell)
        for (double x0 = std::floor(lo.x() / cell) * cell; x0 <= hi.x(); x0 += cell)
          grid[key(Eigen::Vector3d(x0 + 0.5 * cell, y + 0.5 * cell, z + 0.5 * cell))].push_back(static_cast<int>(i));
  }
  double doubled = 0, total = 0;
  for (size_t i = 0; i < n; ++i) {
    total += area[i];
    const auto it = grid.find(key(cen[i]));
    if (it == grid.end()) continue;
    for (int j : it->second) {
      if (static_cast<size_t>(j) == i || area[j] <= 0) continue;
      bool shared = false;
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l < 3; ++l) shared = shared || m.faces[i][k] == m.faces[j][l];
      if (shared || std::abs(nrm[i].dot(nrm[j])) < std::cos(M_PI / 6)) continue;
      const double d = nrm[j].dot(cen[i] - a[j]);
      if (std::abs(d) > tol_m) continue;
      const Eigen::Vector3d q = cen[i] - d * nrm[j];
      const bool inside = (b[j] - a[j]).cross(q - a[j]).dot(nrm[j]) >= 0 &&
                          (c[j] - b[j]).cross(q - b[j]).dot(nrm[j]) >= 0 &&
                          (a[j] - c[j]).cross(q - c[j]).dot(nrm[j]) >= 0;
      if (inside) {
        doubled += area[i];
        break;
      }
    }
  }
  return total > 0 ? doubled / total : 0.0;
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("merge_bench: update_poses and merge_duplicate_surfaces after a loop closure over a drifted map");
  std::string dataset_path, settings_path;
  double drift_m = 0.3, drift_deg = 3.0, revisit_m = 0.5;
  int every = 10, revisit_gap = 300;
  std::string keep;
  app.add_option("DATASET", dataset_path, "Dataset with ground truth that comes back over its start")->required();
  app.add_option("--settings", settings_path, "Settings (Camera.*, Mapping.*); default DATASET/settings.yaml");
  app.add_option("--drift-m", drift_m, "Position drift at the last frame, m")->capture_default_str();
  app.add_option("--drift-deg", drift_deg, "Heading drift at the last frame, deg")->capture_default_str();
  app.add_option("--every", every, "Render every k-th frame for the depth error")->capture_default_str();
  app.add_option("--revisit-m", revisit_m, "A view is revisited within this distance of an earlier camera")
      ->capture_default_str();
  app.add_option("--revisit-gap", revisit_gap, "... that many frames or more earlier")->capture_default_str();
  app.add_option("--keep", keep, "Mapping.merge_keep: score or older (default: the settings')");
  CLI11_PARSE(app, argc, argv);
  try {
    const Settings settings = Settings::load(settings_path.empty() ? dataset_path + "/settings.yaml" : settings_path);
    const auto ds = open_dataset(dataset_path, read_dataset_options(settings));
    const PinholeCamera cam = read_camera(settings);
    MappingOptions mo = read_mapping_options(settings);
    if (!keep.empty()) mo.merge_keep = keep;
    mo.check();
    const std::optional<Trajectory> gt = ds->ground_truth();
    if (!gt || gt->empty()) throw Error(dataset_path + ": no ground truth");
    // The drift: C(s) = C^s, s = 0 at the first pose and 1 at the last; C a
    // heading error about the world's vertical (z, as synth writes it)
    // through the first camera, and a position error.
    const Eigen::Vector3d p0 = gt->front().T_world_cam.translation();
    Pose C = Pose::Identity();
    C.linear() = Eigen::AngleAxisd(drift_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    C.translation() = p0 - C.linear() * p0 + drift_m * Eigen::Vector3d(0.6, 0.3, 0.74).normalized();
    Trajectory drifted = *gt;
    for (size_t i = 0; i < drifted.size(); ++i) {
      const double s = drifted.size() > 1 ? double(i) / double(drifted.size() - 1) : 0.0;
      drifted[i].T_world_cam = pose_power(C, s) * drifted[i].T_world_cam;
    }
    const PoseLookup truth(*gt), drift_lookup(drifted);

    // The views, and which are revisits.
    std::vector<size_t> views;
    std::vector<Pose> view_poses;
    std::vector<bool> revisited;
    for (size_t i = 0; i < ds->size(); i += static_cast<size_t>(every)) {
      const auto T = truth.at(ds->stamp_s(i), 0.02);
      if (!T) continue;
      bool rev = false;
      for (size_t j = 0; j + static_cast<size_t>(revisit_gap) <= i && !rev; ++j)
        if (const auto Tj = truth.at(ds->stamp_s(j), 0.02))
          rev = (Tj->translation() - T->translation()).norm() < revisit_m;
      views.push_back(i);
      view_poses.push_back(*T);
      revisited.push_back(rev);
    }
    // Medians over the revisited views and the others: depth error (cm) and PSNR (dB), and the views' counts.
    struct Split {
      double err_rev, err_other, psnr_rev, psnr_other, coverage;
      size_t n_rev, n_other;
    };
    const auto depth_errors = [&](const TexturedMesh& m) {
      const FidelityReport f = evaluate_fidelity(m, *ds, cam, views, view_poses);
      std::vector<double> rev, other, prev, pother;
      for (size_t k = 0; k < f.views.size(); ++k) {
        if (std::isfinite(f.views[k].median_depth_err_cm))
          (revisited[k] ? rev : other).push_back(f.views[k].median_depth_err_cm);
        if (std::isfinite(f.views[k].psnr_db)) (revisited[k] ? prev : pother).push_back(f.views[k].psnr_db);
      }
      const auto med = [](const std::vector<double>& v) { return v.empty() ? std::nan("") : median(v); };
      return Split{med(rev), med(other), med(prev), med(pother), f.pooled_coverage, rev.size(), other.size()};
    };
    // The floor: the map made with the ground truth.
    OfflineMapResult exact = map_with_poses(*ds, cam, mo, truth);
    const TexturedMesh exact_mesh = exact.mapper->build_mesh();
    const double share_exact = doubled_share(exact_mesh);
    const auto err_exact = depth_errors(exact_mesh);
    exact = OfflineMapResult();

    OfflineMapResult r = map_with_poses(*ds, cam, mo, drift_lookup);
    std::map<int, Pose> corrected;
    for (size_t k = 0; k < r.frames.size(); ++k)
      if (const auto T = truth.at(ds->stamp_s(r.frames[k]), 0.02)) corrected[static_cast<int>(r.frames[k])] = *T;
    const auto err_drifted = depth_errors(r.mapper->build_mesh());
    auto t0 = std::chrono::steady_clock::now();
    r.mapper->update_poses(corrected);
    const double update_ms = ms_since(t0);
    const TexturedMesh before = r.mapper->build_mesh();
    const double share_before = doubled_share(before);
    const auto err_before = depth_errors(before);
    // The anchors the loop closure moved: those whose correction exceeds 1 cm.
    std::vector<int> moved;
    for (size_t k = 0; k < r.frames.size(); ++k) {
      const auto Td = drift_lookup.at(ds->stamp_s(r.frames[k]), 0.02);
      const auto it = corrected.find(static_cast<int>(r.frames[k]));
      if (Td && it != corrected.end() && (Td->translation() - it->second.translation()).norm() > 0.01)
        moved.push_back(it->first);
    }
    const size_t faces_before = r.mapper->num_triangles();
    const SurfaceMergeStats st = r.mapper->merge_duplicate_surfaces(moved);
    // The cost of a local correction: a merge near the last 100 anchors only.
    std::vector<int> last(moved.end() - std::min<std::ptrdiff_t>(100, static_cast<std::ptrdiff_t>(moved.size())),
                          moved.end());
    const SurfaceMergeStats local = r.mapper->merge_duplicate_surfaces(last);
    const TexturedMesh after = r.mapper->build_mesh();
    const double share_after = doubled_share(after);
    const auto err_after = depth_errors(after);

    std::cout << fmt::format(
        "merge_bench: {} frames, {} faces ({} with ground-truth poses), drift {:.2f} m {:.1f} deg, keep {}\n",
        r.frames.size(), faces_before, exact_mesh.num_faces(), drift_m, drift_deg, mo.merge_keep);
    std::cout << fmt::format("  update_poses of {} anchors    {:8.1f} ms\n", corrected.size(), update_ms);
    std::cout << fmt::format("  merge ({} moved anchors)      {:8.1f} ms: {} faces checked, {} with a copy, {} removed, "
                             "{} at the seam\n",
                             moved.size(), st.ms, st.faces_checked, st.faces_duplicated, st.faces_removed,
                             st.faces_retextured);
    std::cout << fmt::format("  merge again near the last {} anchors {:6.1f} ms: {} faces checked, {} removed\n",
                             last.size(), local.ms, local.faces_checked, local.faces_removed);
    std::cout << fmt::format("  doubled area share: ground truth {:.1f}%, corrected before merge {:.1f}%, after {:.1f}%\n",
                             100 * share_exact, 100 * share_before, 100 * share_after);
    const auto row = [](const char* what, const Split& e) {
      return fmt::format("  {:<24} depth error revisited {:5.2f} cm, others {:5.2f} cm (ratio {:.2f}); PSNR {:5.2f} / "
                         "{:5.2f} dB ({} / {} views); coverage {:.1f}%\n",
                         what, e.err_rev, e.err_other, e.err_rev / e.err_other, e.psnr_rev, e.psnr_other, e.n_rev,
                         e.n_other, 100 * e.coverage);
    };
    std::cout << row("ground truth map", err_exact) << row("drifted, at true poses", err_drifted)
              << row("corrected, before merge", err_before) << row("corrected, after merge", err_after);
  } catch (const std::exception& e) {
    std::cerr << "merge_bench: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
