#include "seamesh/eval/ate.h"

#include <gtest/gtest.h>

#include <random>

#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"
#include "seamesh/io/trajectory_io.h"

namespace seamesh {
namespace {

Trajectory random_walk(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  Trajectory t;
  Eigen::Vector3d p(0, 0, 0);
  for (int i = 0; i < n; ++i) {
    p += Eigen::Vector3d(g(rng), g(rng), 0.5 * g(rng)) * 0.1;
    StampedPose s;
    s.stamp_s = 100.0 + i * 0.1;
    s.T_world_cam = make_pose(p, Eigen::Quaterniond(Eigen::AngleAxisd(0.05 * i, Eigen::Vector3d(g(rng), g(rng), 1).normalized())));
    t.push_back(s);
  }
  return t;
}

TEST(Umeyama, RecoversKnownSimilarity) {
  const Trajectory ref = random_walk(50, 1);
  Similarity truth;
  truth.R = Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  truth.t = Eigen::Vector3d(3, -1, 7);
  truth.s = 2.5;
  std::vector<Eigen::Vector3d> src, dst;
  for (const auto& p : ref) {
    src.push_back(p.T_world_cam.translation());
    dst.push_back(truth.s * truth.R * p.T_world_cam.translation() + truth.t);
  }
  const auto S = umeyama(src, dst, true);
  ASSERT_TRUE(S);
  EXPECT_NEAR(S->s, 2.5, 1e-9);
  EXPECT_TRUE(S->R.isApprox(truth.R, 1e-9));
  EXPECT_TRUE(S->t.isApprox(truth.t, 1e-9));
  const auto S3 = umeyama(src, dst, false);
  ASSERT_TRUE(S3);
  EXPECT_DOUBLE_EQ(S3->s, 1.0);
}

TEST(Umeyama, ReflectionIsNotAcceptedAsRotation) {
  const Trajectory ref = random_walk(40, 2);
  std::vector<Eigen::Vector3d> src, dst;
  for (const auto& p : ref) {
    src.push_back(p.T_world_cam.translation());
    Eigen::Vector3d m = p.T_world_cam.translation();
    m.y() = -m.y();  // mirrored copy
    dst.push_back(m);
  }
  const auto S = umeyama(src, dst, false);
  ASSERT_TRUE(S);
  EXPECT_NEAR(S->R.determinant(), 1.0, 1e-9);
  // A mirror cannot be aligned: the residual stays large.
  double err = 0;
  for (size_t i = 0; i < src.size(); ++i) err += (S->R * src[i] + S->t - dst[i]).norm();
  EXPECT_GT(err / src.size(), 0.01);
}

TEST(Umeyama, DegenerateInputGivesNullopt) {
  EXPECT_FALSE(umeyama({{0, 0, 0}, {1, 0, 0}}, {{0, 0, 0}, {1, 0, 0}}, false));
  EXPECT_FALSE(umeyama({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, false));
}

TEST(Association, WalksShorterNearestNotOneToOne) {
  Trajectory ref, est;
  for (int i = 0; i < 10; ++i) {
    StampedPose p;
    p.stamp_s = i * 1.0;
    ref.push_back(p);
  }
  // Two estimates near ref stamp 3 both match it (not one-to-one); one has no partner.
  for (double s : {3.001, 2.996, 7.5, 9.0}) {
    StampedPose p;
    p.stamp_s = s;
    est.push_back(p);
  }
  const auto m = associate_by_time(est, ref, 0.01);
  ASSERT_EQ(m.size(), 3u);
  // Walked in sorted order of the shorter trajectory (est).
  EXPECT_EQ(m[0], std::make_pair(size_t(1), size_t(3)));
  EXPECT_EQ(m[1], std::make_pair(size_t(0), size_t(3)));
  EXPECT_EQ(m[2], std::make_pair(size_t(3), size_t(9)));
}

TEST(Association, GapsDuplicatesAndUnsorted) {
  Trajectory ref, est;
  for (double s : {5.0, 1.0, 3.0, 3.0, 2.0}) {  // unsorted, duplicated stamp
    StampedPose p;
    p.stamp_s = s;
    ref.push_back(p);
  }
  for (double s : {1.0, 2.0, 3.0, 4.0, 5.0, 6.0}) {  // 4 and 6 fall in gaps
    StampedPose p;
    p.stamp_s = s;
    est.push_back(p);
  }
  // est is longer: evo walks ref.
  const auto m = associate_by_time(est, ref, 0.01);
  ASSERT_EQ(m.size(), 5u);
  for (auto [i, j] : m) EXPECT_DOUBLE_EQ(est[i].stamp_s, ref[j].stamp_s);
}

TEST(Ate, ExactCopyUnderSimilarityHasZeroError) {
  const Trajectory ref = random_walk(100, 3);
  Similarity S;
  S.R = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  S.t = Eigen::Vector3d(1, 2, 3);
  S.s = 0.5;
  const Trajectory est = apply_similarity(ref, S);
  AteOptions o;
  o.align = Alignment::kSim3;
  const AteResult r = compute_ate(est, ref, o);
  EXPECT_EQ(r.matched, 100u);
  EXPECT_LT(r.stats.rmse, 1e-9);
  EXPECT_NEAR(r.alignment.s, 2.0, 1e-9);
  o.align = Alignment::kSe3;
  EXPECT_GT(compute_ate(est, ref, o).stats.rmse, 0.01);
}

TEST(Ate, PoseAlignmentRecoversRigidTransformOfRotatingCamera) {
  // A camera that only rotates in place: positions cannot fix the rotation,
  // whole poses can.
  Trajectory ref;
  for (int i = 0; i < 20; ++i) {
    StampedPose p;
    p.stamp_s = i;
    p.T_world_cam = make_pose(Eigen::Vector3d(0.001 * i, 0, 0),
                              Eigen::Quaterniond(Eigen::AngleAxisd(0.05 * i, Eigen::Vector3d(1, 1, 0).normalized())));
    ref.push_back(p);
  }
  Similarity truth;
  truth.R = Eigen::AngleAxisd(0.8, Eigen::Vector3d::UnitY()).toRotationMatrix();
  truth.t = Eigen::Vector3d(0.3, -0.2, 0.1);
  const Trajectory est = apply_similarity(ref, truth);
  std::vector<std::pair<size_t, size_t>> pairs;
  for (size_t i = 0; i < ref.size(); ++i) pairs.emplace_back(i, i);
  const auto S = align_by_poses(est, ref, pairs);
  ASSERT_TRUE(S);
  EXPECT_TRUE(S->R.isApprox(truth.R, 1e-9));
  EXPECT_TRUE(S->t.isApprox(truth.t, 1e-9));
}

TEST(Ate, StatsAreEvoDefinitions) {
  const ErrorStats s = compute_stats({1, 2, 3, 4});
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.sse, 30);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));  // population std, as numpy
  EXPECT_DOUBLE_EQ(s.min, 1);
  EXPECT_DOUBLE_EQ(s.max, 4);
}

TEST(Ate, NoOverlapIsAnError) {
  Trajectory a = random_walk(10, 4), b = random_walk(10, 5);
  for (auto& p : b) p.stamp_s += 1000;
  EXPECT_THROW(compute_ate(a, b, {}), Error);
}

TEST(Rpe, ConstantOffsetHasZeroRelativeError) {
  const Trajectory ref = random_walk(30, 6);
  Similarity S;
  S.R = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
  S.t = Eigen::Vector3d(5, 0, 0);
  const Trajectory est = apply_similarity(ref, S);
  const RpeResult r = compute_rpe(est, ref, {});
  EXPECT_EQ(r.pairs, 29u);
  EXPECT_LT(r.trans_m.max, 1e-9);
  EXPECT_LT(r.rot_deg.max, 1e-6);
}

TEST(Rpe, DeltaInSecondsPairsPosesOneSecondApart) {
  // Stamps 0.1 s apart: 1 s is 10 poses, so 30 poses give pairs (0,10), (10,20).
  const Trajectory ref = random_walk(30, 7);
  Trajectory est = ref;
  // A step of 0.2 m along x between poses 14 and 15 of the estimate: the
  // pair (10, 20) sees it, the pair (0, 10) does not.
  for (size_t i = 15; i < est.size(); ++i) est[i].T_world_cam.translation().x() += 0.2;
  RpeOptions o;
  o.delta = 1.0;
  o.delta_unit = "s";
  const RpeResult r = compute_rpe(est, ref, o);
  ASSERT_EQ(r.pairs, 2u);
  EXPECT_NEAR(r.trans_m.min, 0.0, 1e-9);
  EXPECT_NEAR(r.trans_m.max, 0.2, 1e-9);
  o.all_pairs = true;
  EXPECT_EQ(compute_rpe(est, ref, o).pairs, 20u);  // every start 0..19
  o.delta = 10.0;  // longer than the sequence
  EXPECT_THROW(compute_rpe(est, ref, o), Error);
}

TEST(CropToSpan, KeepsTheReferenceWithinTheRunsStampsAndTolerance) {
  const Trajectory ref = random_walk(50, 8);  // stamps 100.0 .. 104.9
  const Trajectory crop = crop_to_span(ref, {101.005, 102.0, 101.5}, 0.01);
  ASSERT_FALSE(crop.empty());
  EXPECT_NEAR(crop.front().stamp_s, 101.0, 1e-9);  // within 0.01 s before the first stamp
  EXPECT_NEAR(crop.back().stamp_s, 102.0, 1e-9);
  EXPECT_EQ(crop.size(), 11u);
  EXPECT_TRUE(crop_to_span(ref, {}, 0.01).empty());
  EXPECT_TRUE(crop_to_span(ref, {200.0}, 0.01).empty());
}

// Figures of evo_ape (evo 1.x) on its own test data, recomputed by a
// line-by-line reimplementation of evo's sync/umeyama/APE code
// (scripts/evo_reference.py) - see README "Evaluation" and docs/results.md.
struct EvoCase {
  const char* est;
  const char* ref;
  Alignment align;
  bool by_index;
};

TEST(Ate, SharedTrajectoriesMatchIndependentReference) {
  const std::string d = testing::shared_data_dir() + "/trajectories";
  SEAMESH_REQUIRE_DATA(d);
  // Sanity on the real pairs: a SLAM estimate aligns to centimetres, its
  // drifted copy is worse, and monocular keyframes need Sim(3).
  const Trajectory gt = read_trajectory(d + "/freiburg1_xyz-groundtruth.txt");
  AteOptions o;
  o.align = Alignment::kNone;
  const AteResult good = compute_ate(read_trajectory(d + "/freiburg1_xyz-rgbdslam.txt"), gt, o);
  const AteResult drift = compute_ate(read_trajectory(d + "/freiburg1_xyz-rgbdslam_drift.txt"), gt, o);
  EXPECT_LT(good.stats.rmse, 0.05);
  EXPECT_GT(drift.stats.rmse, 3 * good.stats.rmse);
  const Trajectory mono = read_trajectory(d + "/freiburg1_xyz-ORB_kf_mono.txt");
  o.align = Alignment::kSim3;
  const AteResult sim3 = compute_ate(mono, gt, o);
  o.align = Alignment::kSe3;
  EXPECT_LT(sim3.stats.rmse, compute_ate(mono, gt, o).stats.rmse);
  AteOptions k;
  k.match_by_index = true;
  const AteResult kitti = compute_ate(read_trajectory(d + "/KITTI_00_ORB.txt"), read_trajectory(d + "/KITTI_00_gt.txt"), k);
  EXPECT_EQ(kitti.matched, 4541u);

  // RMSE and matched counts from scripts/evo_reference.py (numpy restatement of
  // evo_ape) on the same files; the C++ figures agree with it to < 1e-8.
  const EvoCase cases[] = {
      {"freiburg1_xyz-rgbdslam.txt", "freiburg1_xyz-groundtruth.txt", Alignment::kSe3, false},
      {"freiburg1_xyz-ORB_kf_mono.txt", "freiburg1_xyz-groundtruth.txt", Alignment::kSim3, false},
      {"fr2_desk_ORB.txt", "fr2_desk_groundtruth.txt", Alignment::kSe3, false},
      {"KITTI_00_ORB.txt", "KITTI_00_gt.txt", Alignment::kSim3, true}};
  const double rmse[] = {0.013470089, 0.009754582, 0.008118978, 0.937709074};
  const size_t matched[] = {785, 32, 2174, 4541};
  for (int c = 0; c < 4; ++c) {
    AteOptions oc;
    oc.align = cases[c].align;
    oc.match_by_index = cases[c].by_index;
    const AteResult r = compute_ate(read_trajectory(d + "/" + cases[c].est), read_trajectory(d + "/" + cases[c].ref), oc);
    EXPECT_EQ(r.matched, matched[c]) << cases[c].est;
    EXPECT_NEAR(r.stats.rmse, rmse[c], 1e-8) << cases[c].est;
  }
}

}  // namespace
}  // namespace seamesh
