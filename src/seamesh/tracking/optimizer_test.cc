#include "seamesh/tracking/optimizer.h"

#include <gtest/gtest.h>

#include <random>

#include "seamesh/tracking/map.h"
#include "seamesh/tracking/test_pose.h"

namespace seamesh::tracking {
namespace {

const ProjectionModel kModel{517.3, 516.5, 318.6, 255.3, 40.0};

TEST(Reprojection, JacobiansMatchCentralDifferences) {
  const Pose T = test_pose(0.1, -0.2, 0.3, {0.1, -0.05, 0.2});
  const Eigen::Vector3d p(0.3, -0.2, 1.7);
  const Eigen::Vector3d obs(400, 200, 370);
  for (int dim : {2, 3}) {
    double r[3];
    Eigen::Matrix<double, 3, 6> Jp;
    Eigen::Matrix<double, 3, 3> Jx;
    ASSERT_TRUE(reprojection_residual(kModel, T, p, obs, 0.8, dim, r, &Jp, &Jx));
    const double h = 1e-6;
    for (int k = 0; k < 6; ++k) {
      Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
      d[k] = h;
      double rp[3], rm[3];
      reprojection_residual(kModel, pose_plus(T, d), p, obs, 0.8, dim, rp, nullptr, nullptr);
      reprojection_residual(kModel, pose_plus(T, -d), p, obs, 0.8, dim, rm, nullptr, nullptr);
      for (int i = 0; i < dim; ++i) EXPECT_NEAR(Jp(i, k), (rp[i] - rm[i]) / (2 * h), 1e-3 * (1 + std::abs(Jp(i, k))));
    }
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      d[k] = h;
      double rp[3], rm[3];
      reprojection_residual(kModel, T, p + d, obs, 0.8, dim, rp, nullptr, nullptr);
      reprojection_residual(kModel, T, p - d, obs, 0.8, dim, rm, nullptr, nullptr);
      for (int i = 0; i < dim; ++i) EXPECT_NEAR(Jx(i, k), (rp[i] - rm[i]) / (2 * h), 1e-3 * (1 + std::abs(Jx(i, k))));
    }
  }
}

// The bundle adjustments' parametrisation: t additive, R <- Exp(phi) R.
TEST(BaResidual, JacobiansMatchCentralDifferencesAndAgreeWithTheSe3Residual) {
  const Pose T = test_pose(0.1, -0.2, 0.3, {0.1, -0.05, 0.2});
  const Eigen::Matrix3d R = T.linear();
  const Eigen::Vector3d t = T.translation();
  const Eigen::Vector3d p(0.3, -0.2, 1.7);
  const Eigen::Vector3d obs(400, 200, 370);
  auto rot = [](const Eigen::Vector3d& phi) {
    return phi.norm() < 1e-15 ? Eigen::Matrix3d::Identity()
                              : Eigen::AngleAxisd(phi.norm(), phi.normalized()).toRotationMatrix();
  };
  for (int dim : {2, 3}) {
    double r[3], r6[3];
    Eigen::Matrix3d Jt, Jr, Jx;
    ASSERT_TRUE(ba_residual(kModel, R, t, p, obs, 0.8, dim, r, &Jt, &Jr, &Jx));
    ASSERT_TRUE(reprojection_residual(kModel, T, p, obs, 0.8, dim, r6, nullptr, nullptr));
    for (int i = 0; i < dim; ++i) EXPECT_NEAR(r[i], r6[i], 1e-12);
    if (dim == 2) {
      // The padding row is zero, so neither the cost nor a loss of the squared norm changes.
      EXPECT_EQ(r[2], 0.0);
      EXPECT_TRUE(Jt.row(2).isZero() && Jr.row(2).isZero() && Jx.row(2).isZero());
    }
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      d[k] = h;
      double rp[3], rm[3];
      ba_residual(kModel, R, t + d, p, obs, 0.8, dim, rp, nullptr, nullptr, nullptr);
      ba_residual(kModel, R, t - d, p, obs, 0.8, dim, rm, nullptr, nullptr, nullptr);
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(Jt(i, k), (rp[i] - rm[i]) / (2 * h), 1e-3 * (1 + std::abs(Jt(i, k))));
      ba_residual(kModel, rot(d) * R, t, p, obs, 0.8, dim, rp, nullptr, nullptr, nullptr);
      ba_residual(kModel, rot(-d) * R, t, p, obs, 0.8, dim, rm, nullptr, nullptr, nullptr);
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(Jr(i, k), (rp[i] - rm[i]) / (2 * h), 1e-3 * (1 + std::abs(Jr(i, k))));
      ba_residual(kModel, R, t, p + d, obs, 0.8, dim, rp, nullptr, nullptr, nullptr);
      ba_residual(kModel, R, t, p - d, obs, 0.8, dim, rm, nullptr, nullptr, nullptr);
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(Jx(i, k), (rp[i] - rm[i]) / (2 * h), 1e-3 * (1 + std::abs(Jx(i, k))));
    }
  }
  double r[3];
  EXPECT_FALSE(ba_residual(kModel, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), {0, 0, -1}, obs, 1, 3, r,
                           nullptr, nullptr, nullptr));
}

TEST(So3Exp, MatchesAngleAxisAndItsLeftJacobianComposesSmallSteps) {
  for (const Eigen::Vector3d& w : {Eigen::Vector3d(0.3, -0.5, 0.2), Eigen::Vector3d(1e-8, 2e-8, -1e-8),
                                  Eigen::Vector3d(2.5, 0.4, -1.0), Eigen::Vector3d::Zero().eval()}) {
    Eigen::Matrix3d R, Jl;
    so3_exp(w, R, &Jl);
    const Eigen::Matrix3d R_ref =
        w.norm() == 0 ? Eigen::Matrix3d::Identity() : Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    EXPECT_TRUE(R.isApprox(R_ref, 1e-12)) << w.transpose();
    // Central differences of d -> Log(Exp(w + d) Exp(w)^T) at d = 0 give Jl(w).
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      d[k] = h;
      Eigen::Matrix3d Rp, Rm;
      so3_exp(w + d, Rp, nullptr);
      so3_exp(w - d, Rm, nullptr);
      const Eigen::AngleAxisd ap(Rp * R.transpose()), am(Rm * R.transpose());
      const Eigen::Vector3d col = (ap.angle() * ap.axis() - am.angle() * am.axis()) / (2 * h);
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(Jl(i, k), col[i], 1e-6) << w.transpose();
    }
  }
}

TEST(Reprojection, BehindCameraIsRejected) {
  double r[3];
  EXPECT_FALSE(reprojection_residual(kModel, Pose::Identity(), {0, 0, -1}, {0, 0, 0}, 1, 3, r, nullptr, nullptr));
}

TEST(PosePlus, ZeroIsIdentityAndSmallStepsCompose) {
  const Pose T = test_pose(0.3, 0.1, -0.2, {1, 2, 3});
  EXPECT_TRUE(pose_plus(T, Eigen::Matrix<double, 6, 1>::Zero()).isApprox(T));
  Eigen::Matrix<double, 6, 1> d;
  d << 0.1, 0, 0, 0, 0, 0;
  EXPECT_NEAR((pose_plus(T, d).translation() - T.translation()).x(), 0.1, 1e-12);
}

// A synthetic frame observing known points from a known pose.
struct Scene {
  std::shared_ptr<FrameCamera> cam;
  Frame frame;
  Pose T_true;
};

Scene make_scene(double pixel_noise, double outlier_fraction, unsigned seed, bool with_depth = true) {
  Scene s;
  const PinholeCamera camera(640, 480, kModel.fx, kModel.fy, kModel.cx, kModel.cy);
  s.cam = std::make_shared<FrameCamera>(FrameCamera::make(camera, 40.0, 3.0, ScalePyramid::make(8, 1.2)));
  s.T_true = test_pose(0.05, -0.1, 0.02, {0.1, -0.05, 0.08});
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1.5, 1.5), Z(1.0, 4.0), P(0, 1);
  std::normal_distribution<double> N(0, pixel_noise);
  Frame& f = s.frame;
  f.id = 1;
  f.cam = s.cam;
  const int n = 300;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d p_cam(U(rng), U(rng) * 0.8, Z(rng));
    const Eigen::Vector3d p_world = s.T_true.inverse() * p_cam;
    Eigen::Vector2d px = camera.project_undistorted(p_cam) + Eigen::Vector2d(N(rng), N(rng));
    double depth = with_depth ? p_cam.z() : -1;
    if (P(rng) < outlier_fraction) px += Eigen::Vector2d(30 + 40 * P(rng), -30 - 40 * P(rng));
    f.features.px.push_back(px);
    f.features.octave.push_back(0);
    f.features.angle_deg.push_back(0);
    f.features.depth_m.push_back(depth);
    f.features.u_right.push_back(depth > 0 ? px.x() - 40.0 / depth + N(rng) : -1);
    f.points.push_back(std::make_shared<MapPoint>(i, p_world, nullptr, 0));
  }
  f.outlier.assign(n, 0);
  f.T_cam_world = Pose::Identity();  // start far from the truth
  return s;
}

double rotation_error_deg(const Pose& a, const Pose& b) {
  return rotation_angle_rad((a.linear() * b.linear().transpose())) * 180 / M_PI;
}

TEST(OptimizePose, RecoversExactPoseWithoutNoise) {
  Scene s = make_scene(0.0, 0.0, 1);
  const int inliers = optimize_pose(s.frame);
  EXPECT_EQ(inliers, 300);
  EXPECT_LT((s.frame.T_cam_world.translation() - s.T_true.translation()).norm(), 1e-6);
  EXPECT_LT(rotation_error_deg(s.frame.T_cam_world, s.T_true), 1e-5);
}

TEST(OptimizePose, RecoversPoseWithNoiseAndOutliers) {
  Scene s = make_scene(1.0, 0.2, 2);
  const int inliers = optimize_pose(s.frame);
  EXPECT_GT(inliers, 200);
  EXPECT_LT((s.frame.T_cam_world.translation() - s.T_true.translation()).norm(), 0.01);
  EXPECT_LT(rotation_error_deg(s.frame.T_cam_world, s.T_true), 0.2);
  // The gross outliers are flagged.
  int flagged = 0;
  for (char o : s.frame.outlier) flagged += o;
  EXPECT_GT(flagged, 40);
}

TEST(OptimizePose, ReturnsAnOrthonormalRotationFromASlightlySkewedStart) {
  // The result seeds the next frame's prediction: a rotation that is not
  // quite orthogonal would compound from frame to frame.
  Scene s = make_scene(0.5, 0.0, 4);
  s.frame.T_cam_world = s.T_true;
  s.frame.T_cam_world.linear() *= Eigen::Matrix3d(Eigen::Vector3d(1 + 1e-4, 1 - 1e-4, 1).asDiagonal());
  optimize_pose(s.frame);
  const Eigen::Matrix3d R = s.frame.T_cam_world.linear();
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  EXPECT_LT(rotation_error_deg(s.frame.T_cam_world, s.T_true), 0.2);
}

TEST(OptimizePose, MonocularObservationsAlsoRecoverThePose) {
  Scene s = make_scene(0.5, 0.1, 3, /*with_depth=*/false);
  s.frame.T_cam_world = test_pose(0.03, -0.08, 0.0, {0.08, -0.03, 0.05});  // mono needs a closer start
  optimize_pose(s.frame);
  EXPECT_LT((s.frame.T_cam_world.translation() - s.T_true.translation()).norm(), 0.02);
  EXPECT_LT(rotation_error_deg(s.frame.T_cam_world, s.T_true), 0.3);
}

TEST(OptimizePose, TooFewMatchesLeavesThePose) {
  Scene s = make_scene(0.0, 0.0, 4);
  for (size_t i = 2; i < s.frame.points.size(); ++i) s.frame.points[i] = nullptr;
  EXPECT_EQ(optimize_pose(s.frame), 0);
  EXPECT_TRUE(s.frame.T_cam_world.isApprox(Pose::Identity()));
}

// A synthetic map: keyframes on an arc looking at points, true observations
// (with noise), keyframe poses and point positions perturbed as drift would.
struct BaScene {
  std::shared_ptr<FrameCamera> cam;
  Map map;
  std::vector<Pose> T_true;
  std::vector<KeyFrame*> kfs;
};

void make_ba_scene(BaScene& s, double pixel_noise, unsigned seed) {
  const PinholeCamera camera(640, 480, kModel.fx, kModel.fy, kModel.cx, kModel.cy);
  s.cam = std::make_shared<FrameCamera>(FrameCamera::make(camera, 40.0, 3.0, ScalePyramid::make(8, 1.2)));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1.5, 1.5), Z(2.0, 4.0);
  std::normal_distribution<double> N(0, 1);
  std::vector<Eigen::Vector3d> P;
  for (int i = 0; i < 250; ++i) P.emplace_back(U(rng), U(rng) * 0.8, Z(rng));
  const int n_kf = 6;
  for (int k = 0; k < n_kf; ++k) s.T_true.push_back(test_pose(0.01 * k, 0.04 * k, -0.01 * k, {-0.08 * k, 0.01 * k, 0.02 * k}));
  std::vector<std::vector<int>> seen(n_kf);
  for (int k = 0; k < n_kf; ++k) {
    Frame f;
    f.id = k;
    f.cam = s.cam;
    for (size_t i = 0; i < P.size(); ++i) {
      const Eigen::Vector3d pc = s.T_true[k] * P[i];
      const Eigen::Vector2d px = camera.project_undistorted(pc) + pixel_noise * Eigen::Vector2d(N(rng), N(rng));
      if (pc.z() <= 0.1 || px.x() < 0 || px.y() < 0 || px.x() >= 640 || px.y() >= 480) continue;
      f.features.px.push_back(px);
      f.features.octave.push_back(0);
      f.features.angle_deg.push_back(0);
      f.features.depth_m.push_back(pc.z());
      f.features.u_right.push_back(px.x() - 40.0 / pc.z() + pixel_noise * N(rng));
      seen[k].push_back(static_cast<int>(i));
    }
    f.features.descriptors = cv::Mat::zeros(static_cast<int>(f.features.size()), 32, CV_8U);
    f.points.assign(f.features.size(), nullptr);
    f.outlier.assign(f.features.size(), 0);
    // Drift: later keyframes are further off (keyframe 0 is the exact anchor).
    Eigen::Matrix<double, 6, 1> d;
    d << 0.01 * k, -0.008 * k, 0.006 * k, 0.004 * k, -0.003 * k, 0.002 * k;
    f.T_cam_world = pose_plus(s.T_true[k], d);
    s.kfs.push_back(s.map.add_keyframe(f));
  }
  std::vector<MapPointPtr> mps(P.size());
  for (int k = 0; k < n_kf; ++k)
    for (size_t j = 0; j < seen[k].size(); ++j) {
      const int i = seen[k][j];
      if (!mps[i]) mps[i] = s.map.add_point(P[i] + Eigen::Vector3d(0.02, -0.01, 0.03), s.kfs[k]);
      Map::add_observation(mps[i], s.kfs[k], static_cast<int>(j));
    }
}

double mean_pose_error_m(const BaScene& s) {
  double e = 0;
  for (size_t k = 0; k < s.kfs.size(); ++k)
    e += (s.kfs[k]->camera_center() - s.T_true[k].inverse().translation()).norm();
  return e / s.kfs.size();
}

TEST(GlobalBa, RemovesDriftOfKeyframesAndPoints) {
  BaScene s;
  make_ba_scene(s, 0.5, 5);
  const double before = mean_pose_error_m(s);
  ASSERT_GT(before, 0.02);
  const GlobalBaStats st = global_bundle_adjustment(s.map);
  EXPECT_EQ(st.keyframes, 6);
  EXPECT_GT(st.points, 200);
  EXPECT_LT(st.outliers, st.observations / 20);
  EXPECT_LT(st.mean_chi2_after, 3.0);  // about the noise's 3 dof, not the drift's
  EXPECT_LT(mean_pose_error_m(s), 0.1 * before);
  EXPECT_LT(mean_pose_error_m(s), 0.005);
  // The anchor did not move.
  EXPECT_TRUE(s.kfs[0]->T_cam_world().isApprox(s.T_true[0], 1e-12));
}

// A local BA window of 3 around keyframe 5: it and its 2 best covisibles are
// free (flagged in the result), the other three see the same points and
// are fixed, put at their true poses; the free ones keep their drift.
std::vector<char> window_around_last(BaScene& s) {
  for (KeyFrame* kf : s.kfs) Map::update_connections(kf);
  std::vector<char> is_free(s.kfs.size(), 0);
  is_free[5] = 1;
  for (KeyFrame* c : s.kfs[5]->best_covisibles(2)) is_free[c->id] = 1;
  for (size_t k = 0; k < s.kfs.size(); ++k)
    if (!is_free[k]) s.kfs[k]->set_pose(s.T_true[k]);
  return is_free;
}

TEST(LocalBa, FixedKeyframesStayPutAndAnchorTheLocalOnes) {
  BaScene s;
  make_ba_scene(s, 0.3, 11);
  // The free keyframes start 0.01-0.06 m off.
  const std::vector<char> is_free = window_around_last(s);
  LocalBaOptions o;
  o.max_local_keyframes = 3;
  const LocalBaStats st = local_bundle_adjustment(s.kfs[5], s.map, o);
  EXPECT_EQ(st.local_keyframes, 3);
  EXPECT_EQ(st.fixed_keyframes, 3);
  EXPECT_GT(st.observations, 600);
  for (size_t k = 0; k < s.kfs.size(); ++k) {
    if (!is_free[k]) {
      EXPECT_TRUE(s.kfs[k]->T_cam_world().isApprox(s.T_true[k], 1e-12)) << "fixed keyframe " << k << " moved";
      continue;
    }
    const double e = (s.kfs[k]->camera_center() - s.T_true[k].inverse().translation()).norm();
    EXPECT_LT(e, 0.005) << "free keyframe " << k;
  }
}

// The refinement stage (no loss, outliers left out) is what takes local BA
// to the least-squares solution of the inliers: with exact inliers and gross
// outliers one refinement step brings the poses an order of magnitude
// closer, where the Huber stage alone is pulled off by the outliers. Both
// stages share one Ceres solve, switched at the refinement's first
// evaluation (BaSchedule); without the switch the refinement step would
// still see the outliers.
TEST(LocalBa, RefinementDropsTheOutliersAndRefitsTheInliers) {
  auto run = [](int iterations_refine, int& removed, int& corrupted) {
    BaScene s;
    make_ba_scene(s, 0.0, 17);
    const std::vector<char> is_free = window_around_last(s);
    // Every 25th observation of every keyframe 20 px off (a mismatch).
    corrupted = 0;
    for (KeyFrame* kf : s.kfs)
      for (size_t j = 0; j < kf->features.px.size(); j += 25) {
        kf->features.px[j].x() += 20.0;
        kf->features.u_right[j] += 20.0;
        ++corrupted;
      }
    LocalBaOptions o;
    o.max_local_keyframes = 3;
    o.iterations_refine = iterations_refine;
    const LocalBaStats st = local_bundle_adjustment(s.kfs[5], s.map, o);
    removed = st.outliers_removed;
    double worst = 0;
    for (size_t k = 0; k < s.kfs.size(); ++k)
      if (is_free[k]) worst = std::max(worst, (s.kfs[k]->camera_center() - s.T_true[k].inverse().translation()).norm());
    return worst;
  };
  int removed_huber = 0, removed_refined = 0, corrupted = 0;
  const double huber_only = run(0, removed_huber, corrupted);
  const double refined = run(1, removed_refined, corrupted);
  ASSERT_GT(corrupted, 40);
  // Every corrupted observation in the window is found (some belong to
  // points left out of the window), and few good ones with them.
  EXPECT_GT(removed_refined, corrupted / 3);
  EXPECT_LE(removed_refined, corrupted);
  // Measured: 2.2 mm after the Huber stage, 0.13 mm after one refinement
  // step (one Gauss-Newton step from there, on the inliers).
  EXPECT_GT(huber_only, 1e-3);
  EXPECT_LT(refined, 3e-4);
}

TEST(GlobalBa, SingleKeyframeMapIsLeftAsItIs) {
  Map map;
  const PinholeCamera camera(640, 480, kModel.fx, kModel.fy, kModel.cx, kModel.cy);
  auto cam = std::make_shared<FrameCamera>(FrameCamera::make(camera, 40.0, 3.0, ScalePyramid::make(8, 1.2)));
  Frame f;
  f.cam = cam;
  f.T_cam_world = test_pose(0.1, 0, 0, {0.1, 0, 0});
  map.add_keyframe(f);
  const GlobalBaStats st = global_bundle_adjustment(map);
  EXPECT_EQ(st.observations, 0);
  EXPECT_TRUE(map.keyframe(0)->T_cam_world().isApprox(f.T_cam_world));
}

}  // namespace
}  // namespace seamesh::tracking

namespace seamesh::tracking {
namespace {

// A square circuit of 40 poses: odometry edges measured with a small bias
// in heading (drift), one loop edge from the last pose back to the first
// measured exactly. The graph spreads the loop's error over the circuit.
TEST(PoseGraph, ALoopEdgeTakesOutAccumulatedDrift) {
  const int n = 40;
  std::vector<Pose> truth(n);
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    Pose T_world_cam = Pose::Identity();
    T_world_cam.linear() = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix();
    T_world_cam.translation() = Eigen::Vector3d(5 * std::sin(a), 0.1 * std::sin(3 * a), 5 * (1 - std::cos(a)));
    truth[i] = T_world_cam.inverse();
  }
  const Pose bias = test_pose(0.0, 0.01, 0.0, {0.01, 0.0, 0.0});
  std::vector<PoseGraphEdge> edges;
  std::vector<Pose> est(n);
  est[0] = truth[0];
  for (int i = 1; i < n; ++i) {
    const Pose T_prev_cur = truth[i - 1] * truth[i].inverse();
    const Pose meas = T_prev_cur * bias;
    edges.push_back({i - 1, i, meas, 1.0});
    est[i] = meas.inverse() * est[i - 1];  // dead reckoning with the biased odometry
  }
  edges.push_back({n - 1, 0, truth[n - 1] * truth[0].inverse(), 1.0});
  auto err = [&](const std::vector<Pose>& T) {
    double e = 0;
    for (int i = 0; i < n; ++i) e = std::max(e, (T[i].inverse().translation() - truth[i].inverse().translation()).norm());
    return e;
  };
  const double before = err(est);
  ASSERT_GT(before, 0.5);
  std::vector<char> fixed(n, 0);
  fixed[0] = 1;
  const PoseGraphStats st = optimize_pose_graph(est, fixed, edges, 50);
  EXPECT_EQ(st.nodes, n);
  EXPECT_EQ(st.edges, n);
  EXPECT_LT(st.final_cost, st.initial_cost);
  EXPECT_LT(err(est), 0.25 * before);
  EXPECT_TRUE(est[0].isApprox(truth[0], 1e-12));
  for (const Pose& T : est) EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-9);
}

// The loop closer's global BA solves on a snapshot with the map unlocked:
// same solution as the locked one when nothing changes meanwhile, and the
// hooks run around the write-back.
TEST(GlobalBa, UnlockedSolveMatchesTheLockedOneAndCallsTheHooks) {
  BaScene a, b;
  make_ba_scene(a, 0.5, 9);
  make_ba_scene(b, 0.5, 9);
  global_bundle_adjustment(a.map);
  GlobalBaOptions o;
  o.unlocked = true;
  int paused = 0, resumed = 0;
  o.pause_writers = [&] { ++paused; };
  o.resume_writers = [&] { ++resumed; };
  global_bundle_adjustment(b.map, o);
  // Writers are held around the snapshot and around the write-back.
  EXPECT_EQ(paused, 2);
  EXPECT_EQ(resumed, 2);
  for (size_t k = 0; k < a.kfs.size(); ++k)
    EXPECT_TRUE(a.kfs[k]->T_cam_world().isApprox(b.kfs[k]->T_cam_world(), 1e-9)) << "keyframe " << k;
  // The normals and distance ranges written back (computed off the lock) are
  // what update_normal_and_depth gives on the solved map.
  ASSERT_GT(b.map.points().size(), 0u);
  for (const auto& [id, mp] : b.map.points()) {
    if (mp->observations.size() < 2) continue;  // not in the problem, never written back
    const Eigen::Vector3d normal = mp->normal;
    const double min_d = mp->min_distance, max_d = mp->max_distance;
    mp->update_normal_and_depth();
    EXPECT_EQ(normal, mp->normal) << "point " << id;
    EXPECT_EQ(min_d, mp->min_distance) << "point " << id;
    EXPECT_EQ(max_d, mp->max_distance) << "point " << id;
  }
  // Beside a tracker (FrameGate): the solve runs on a lowest-priority thread
  // and waits for the tracker's frames, and gives the same solution. Here the
  // tracker stays inside one frame throughout: the solve waits for it once,
  // at most BaStageSwitch's bound, and goes on.
  {
    BaScene c;
    make_ba_scene(c, 0.5, 9);
    c.map.frame_gate.enter(41);
    GlobalBaOptions g;
    g.unlocked = true;
    g.yield_to = &c.map.frame_gate;
    const GlobalBaStats st = global_bundle_adjustment(c.map, g);
    c.map.frame_gate.leave();
    EXPECT_GT(st.observations, 0);
    for (size_t k = 0; k < a.kfs.size(); ++k)
      EXPECT_TRUE(a.kfs[k]->T_cam_world().isApprox(c.kfs[k]->T_cam_world(), 1e-9)) << "keyframe " << k;
  }
  // A segment filter that matches nothing leaves the map as it is.
  const Pose before = b.kfs[3]->T_cam_world();
  GlobalBaOptions none;
  none.map_id = 7;
  EXPECT_EQ(global_bundle_adjustment(b.map, none).keyframes, 0);
  EXPECT_TRUE(b.kfs[3]->T_cam_world().isApprox(before, 0));
}

}  // namespace
}  // namespace seamesh::tracking
