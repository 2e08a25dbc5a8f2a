// End to end on real data: the first frames of tum_fr1_rpy_150 with
// ground-truth poses, mapped, written, read back and rendered at held-out
// frames. Skips when the data is absent.
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <optional>

#include "seamesh/core/camera_settings.h"
#include "seamesh/core/settings.h"
#include "seamesh/core/testing.h"
#include "seamesh/eval/trajectory_noise.h"
#include "seamesh/io/dataset.h"
#include "seamesh/mapping/map_eval.h"
#include "seamesh/mapping/map_outputs.h"
#include "seamesh/mapping/mesh_writers.h"
#include "seamesh/mapping/offline_mapping.h"

namespace seamesh {
namespace {

// tum_fr1_rpy_150 with its ground truth and the TUM fr1 camera of
// settings/tum_fr1.yaml; skips the test when the data is absent.
class MappingTum : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string path = testing::shared_data_dir() + "/tum_fr1_rpy_150";
    SEAMESH_REQUIRE_DATA(path + "/rgb.txt");
    ds = open_dataset(path);
    gt = ds->ground_truth();
    ASSERT_TRUE(gt.has_value());
  }
  std::unique_ptr<Dataset> ds;
  std::optional<Trajectory> gt;
  const PinholeCamera cam = read_camera(Settings::load(SEAMESH_SETTINGS_DIR "/tum_fr1.yaml"));
};

TEST_F(MappingTum, MapsRealFramesFaithfully) {
  OfflineMapOptions run;
  run.last = 40;
  run.use_frame = [](size_t i) { return i % 10 != 5; };  // frames 5, 15, 25, 35 held out
  const PoseLookup poses(*gt);
  const OfflineMapResult r = map_with_poses(*ds, cam, MappingOptions(), poses, run);
  ASSERT_EQ(r.stats.size() + r.skipped_no_pose, 36u);
  const TexturedMesh mesh = r.mapper->build_mesh();
  ASSERT_GT(mesh.num_faces(), 1000u);
  ASSERT_TRUE(mesh.has_texture());

  std::vector<size_t> views;
  std::vector<Pose> view_poses;
  for (size_t i = 5; i < 40; i += 10)
    if (const auto T = poses.at(ds->stamp_s(i), 0.02)) {
      views.push_back(i);
      view_poses.push_back(*T);
    }
  ASSERT_FALSE(views.empty());
  const FidelityReport fid = evaluate_fidelity(mesh, *ds, cam, views, view_poses);
  EXPECT_GT(fid.median_coverage, 0.6);
  EXPECT_LT(fid.median_depth_err_cm, 2.5);
  EXPECT_GT(fid.median_psnr_db, 18.0);

  const std::string out = testing::make_temp_dir("mapping_tum");
  const MapOutputPaths p = write_map_outputs(out, *r.mapper, r.trajectory, r.stats);
  EXPECT_EQ(p.vertices, mesh.num_vertices());
  const GlbInfo info = read_glb_info(p.glb);
  EXPECT_EQ(info.triangles, mesh.num_faces());
  EXPECT_EQ(info.line_strip_points, r.trajectory.size());
  EXPECT_TRUE(std::filesystem::exists(out + "/mesh_atlas0.jpg"));
  EXPECT_TRUE(std::filesystem::exists(p.csv));
}

TEST_F(MappingTum, PoseRefinementTakesADriftingLocalisationBackOntoTheSurface) {
  // Poses that drift as a DVL/INS does (50 mm and 2.5 deg per sqrt(s)):
  // without refinement each frame's surface lands centimetres beside the
  // last ones'; aligned to the window, the frames agree again.
  const PoseLookup drifting(with_random_walk_drift(*gt, 50, 2.5, 7));
  OfflineMapOptions run;
  run.last = 60;
  struct Fidelity {
    double depth_cm, psnr_db;
    int refined;
  };
  const auto map_and_render = [&](bool refine) {
    MappingOptions o;
    o.refine_poses = refine;
    const OfflineMapResult r = map_with_poses(*ds, cam, o, drifting, run);
    int refined = 0;
    for (const auto& s : r.stats) refined += s.refine_points > 0;
    std::vector<size_t> views;
    std::vector<Pose> poses;
    for (size_t i = 10; i < 60; i += 10)  // at the poses the frames were mapped with
      if (const auto T = pose_in_map(r, drifting, ds->stamp_s(i))) {
        views.push_back(i);
        poses.push_back(*T);
      }
    const FidelityReport f = evaluate_fidelity(r.mapper->build_mesh(), *ds, cam, views, poses);
    return Fidelity{f.median_depth_err_cm, f.median_psnr_db, refined};
  };
  const Fidelity off = map_and_render(false), on = map_and_render(true);
  EXPECT_EQ(off.refined, 0);
  EXPECT_GT(on.refined, 50);
  EXPECT_LT(on.depth_cm, 0.5 * off.depth_cm) << "depth error " << off.depth_cm << " -> " << on.depth_cm << " cm";
  EXPECT_GT(on.psnr_db, off.psnr_db + 2.0) << "PSNR " << off.psnr_db << " -> " << on.psnr_db << " dB";
}

}  // namespace
}  // namespace seamesh
