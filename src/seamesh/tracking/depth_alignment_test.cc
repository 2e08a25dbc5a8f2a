#include "seamesh/tracking/depth_alignment.h"

#include <gtest/gtest.h>

#include <random>

#include "seamesh/core/error.h"
#include "seamesh/tracking/map.h"
#include "seamesh/tracking/optimizer.h"
#include "seamesh/tracking/test_pose.h"

namespace seamesh::tracking {
namespace {

const PinholeCamera kCamera(640, 480, 517.3, 516.5, 318.6, 255.3);

// A room's corner seen from inside: a wall at x = -1, a floor at y = 0.8 and
// a back wall at z = 3 (world frame, camera looking along +z). Three planes
// with independent normals fix all six degrees of freedom.
cv::Mat render_corner(const Pose& T_cam_world) {
  const Pose T_world_cam = T_cam_world.inverse();
  const Eigen::Vector3d o = T_world_cam.translation();
  const Eigen::Vector4d planes[3] = {{1, 0, 0, 1}, {0, 1, 0, -0.8}, {0, 0, 1, -3}};  // n.x + d = 0
  cv::Mat depth(kCamera.height(), kCamera.width(), CV_32F, cv::Scalar(0.f));
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) {
      const Eigen::Vector3d ray_cam = kCamera.unproject(Eigen::Vector2d(u, v), 1.0);
      const Eigen::Vector3d ray = T_world_cam.linear() * ray_cam;
      double best = 1e9;
      for (const auto& p : planes) {
        const double den = p.head<3>().dot(ray);
        if (std::abs(den) < 1e-9) continue;
        const double s = -(p.head<3>().dot(o) + p[3]) / den;
        if (s > 0 && s < best) best = s;
      }
      if (best < 1e9) depth.at<float>(v, u) = static_cast<float>(best);  // ray_cam.z == 1: s is the depth
    }
  return depth;
}

TEST(DepthGrid, NormalsFaceTheCameraAndStopAtADepthStepAndAHole) {
  cv::Mat depth(480, 640, CV_32F, cv::Scalar(2.f));
  depth.colRange(320, 640).setTo(3.f);
  depth(cv::Rect(100, 100, 40, 40)).setTo(0.f);
  const DepthGridBuilder builder(kCamera, 4);
  const DepthGrid g = builder.build(depth, nullptr);
  ASSERT_EQ(g.cols, 160);
  ASSERT_EQ(g.rows, 120);
  auto at = [&](int c, int r) { return r * g.cols + c; };
  // On the plane: the normal is -z (towards the camera) and the point on the ray.
  const int i = at(40, 60);
  ASSERT_TRUE(std::isfinite(g.normal[i].x()));
  EXPECT_NEAR(g.normal[i].z(), -1.0, 1e-5);
  EXPECT_NEAR(g.point[i].z(), 2.0, 1e-6);
  const Eigen::Vector3d ray = kCamera.unproject(Eigen::Vector2d(40 * 4 + 2, 60 * 4 + 2), 2.0);
  EXPECT_NEAR((g.point[i].cast<double>() - ray).norm(), 0.0, 1e-5);
  // Beside the step (nodes 79 and 80 are on either side of column 320): points, no normals.
  EXPECT_TRUE(std::isfinite(g.point[at(79, 60)].x()));
  EXPECT_FALSE(std::isfinite(g.normal[at(79, 60)].x()));
  EXPECT_FALSE(std::isfinite(g.normal[at(80, 60)].x()));
  EXPECT_TRUE(std::isfinite(g.normal[at(82, 60)].x()));
  // In the hole: no point; next to it: no normal.
  EXPECT_FALSE(std::isfinite(g.point[at(30, 30)].x()));
  EXPECT_FALSE(std::isfinite(g.normal[at(24, 30)].x()));
  EXPECT_TRUE(std::isfinite(g.normal[at(20, 30)].x()));
  // The nearest node of a raw pixel.
  EXPECT_EQ(g.node_at({162.0, 241.0}), at(40, 60));
  EXPECT_EQ(g.node_at({-1.0, 10.0}), -1);
  EXPECT_EQ(g.node_at({640.0, 10.0}), -1);
}

TEST(DepthGrid, TheColourStampFrameFollowsTheDepthCameraMotion) {
  cv::Mat depth(480, 640, CV_32F, cv::Scalar(2.f));
  const DepthGridBuilder builder(kCamera, 4);
  Pose T_depth_color = Pose::Identity();
  T_depth_color.translation() = Eigen::Vector3d(0.01, 0, 0);
  const DepthGrid plain = builder.build(depth, nullptr), moved = builder.build(depth, &T_depth_color);
  const int i = 60 * plain.cols + 40;
  EXPECT_NEAR((moved.point[i] - plain.point[i]).x(), -0.01, 1e-6);
  EXPECT_THROW(builder.build(cv::Mat(10, 10, CV_32F), nullptr), Error);
}

TEST(DepthGrid, AModelsStrideGivesTheSameNormalsAtItsNodes) {
  const Pose T = test_pose(0.02, -0.03, 0.01, {0.05, -0.02, 0.0});
  const cv::Mat depth = render_corner(T);
  const DepthGridBuilder builder(kCamera, 4);
  const DepthGrid full = builder.build(depth, nullptr), sparse = builder.build(depth, nullptr, 4);
  DepthConstraint a, b;
  set_model(a, full, T, 4);
  set_model(b, sparse, T, 4);
  ASSERT_GT(a.model_world.size(), 800u);
  ASSERT_EQ(a.model_world.size(), b.model_world.size());
  for (size_t i = 0; i < a.model_world.size(); ++i) {
    EXPECT_LT((a.model_world[i] - b.model_world[i]).norm(), 1e-9);
    EXPECT_LT((a.model_normal_world[i] - b.model_normal_world[i]).norm(), 1e-9);
  }
  // Off the model's lattice nothing is computed.
  int lifted = 0;
  for (const auto& p : sparse.point) lifted += std::isfinite(p.x());
  EXPECT_LT(lifted, static_cast<int>(full.point.size()) / 2);
}

// A frame with few matches whose map points are all off by the same offset
// (a map built from a drifted stretch): the matches agree with one another
// on a pose that is off by that offset. The depth, aligned to the last
// frame's surface, holds the pose.
struct Frames {
  std::shared_ptr<FrameCamera> cam;
  Frame frame;
  Pose T_true, T_last;
  DepthGrid last_grid, cur_grid;
};

Frames make_frames(int matches, const Eigen::Vector3d& map_offset, unsigned seed) {
  Frames s;
  s.cam = std::make_shared<FrameCamera>(FrameCamera::make(kCamera, 40.0, 3.0, ScalePyramid::make(8, 1.2)));
  s.T_last = test_pose(0.02, -0.03, 0.01, {0.05, -0.02, 0.0});
  s.T_true = test_pose(0.03, -0.05, 0.015, {0.07, -0.03, 0.02});
  const DepthGridBuilder builder(kCamera, 4);
  s.last_grid = builder.build(render_corner(s.T_last), nullptr);
  s.cur_grid = builder.build(render_corner(s.T_true), nullptr);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0), Z(1.5, 2.8);
  Frame& f = s.frame;
  f.id = 2;
  f.cam = s.cam;
  for (int i = 0; i < matches; ++i) {
    const Eigen::Vector3d p_cam(U(rng), U(rng) * 0.7, Z(rng));
    const Eigen::Vector2d px = kCamera.project_undistorted(p_cam);
    f.features.px.push_back(px);
    f.features.octave.push_back(0);
    f.features.angle_deg.push_back(0);
    f.features.depth_m.push_back(p_cam.z());
    f.features.u_right.push_back(px.x() - 40.0 / p_cam.z());
    f.points.push_back(std::make_shared<MapPoint>(i, s.T_true.inverse() * p_cam + map_offset, nullptr, 0));
  }
  f.outlier.assign(matches, 0);
  f.T_cam_world = s.T_last;  // the prediction: the last frame's pose
  return s;
}

double translation_error_m(const Pose& a, const Pose& b) {
  return (a.inverse().translation() - b.inverse().translation()).norm();
}

DepthConstraint constraint_of(const Frames& s, double sigma_m) {
  DepthConstraint c;
  c.camera = &kCamera;
  c.frame = &s.cur_grid;
  c.sigma_m = sigma_m;
  set_model(c, s.last_grid, s.T_last, 4);
  return c;
}

TEST(DepthAlignment, HoldsThePoseThatAFewBiasedMatchesAgreeOn) {
  const Eigen::Vector3d offset(0.04, -0.03, 0.05);
  Frames orb_only = make_frames(15, offset, 1);
  optimize_pose(orb_only.frame);
  const double err_orb = translation_error_m(orb_only.frame.T_cam_world, orb_only.T_true);
  EXPECT_GT(err_orb, 0.05);

  // The weight decides how far: at 5 mm (at 1 m; 2-4 cm at these depths)
  // the pose moves more than halfway to the truth, at 1 mm nearly all of it.
  for (const double sigma : {0.005, 0.001}) {
    Frames with_depth = make_frames(15, offset, 1);
    const DepthConstraint c = constraint_of(with_depth, sigma);
    ASSERT_GT(c.model_world.size(), 800u);
    PoseOptimizationOptions po;
    po.depth = &c;
    int pairs = 0;
    optimize_pose(with_depth.frame, po, &pairs);
    EXPECT_GT(pairs, 600);
    const double err_depth = translation_error_m(with_depth.frame.T_cam_world, with_depth.T_true);
    EXPECT_LT(err_depth, sigma > 0.002 ? 0.5 * err_orb : 0.01) << "sigma " << sigma << ", ORB only: " << err_orb;
  }
}

TEST(DepthAlignment, AgreesWithExactMatchesAndLeavesThemInliers) {
  Frames s = make_frames(200, Eigen::Vector3d::Zero(), 2);
  const DepthConstraint c = constraint_of(s, 0.02);
  PoseOptimizationOptions po;
  po.depth = &c;
  EXPECT_EQ(optimize_pose(s.frame, po), 200);
  EXPECT_LT(translation_error_m(s.frame.T_cam_world, s.T_true), 1e-3);
  EXPECT_LT(rotation_angle_rad(s.frame.T_cam_world.linear() * s.T_true.linear().transpose()), 1e-3);
}

TEST(DepthAlignment, TooFewPairsLeaveTheReprojectionsAlone) {
  // A frame whose depth is empty gives no pairs: the same pose as without the term.
  Frames a = make_frames(40, Eigen::Vector3d(0.02, 0, 0), 3), b = make_frames(40, Eigen::Vector3d(0.02, 0, 0), 3);
  DepthConstraint c = constraint_of(a, 0.005);
  const DepthGrid empty_grid = DepthGridBuilder(kCamera, 4).build(cv::Mat(480, 640, CV_32F, cv::Scalar(0.f)), nullptr);
  c.frame = &empty_grid;
  PoseOptimizationOptions po;
  po.depth = &c;
  int pairs = -1;
  optimize_pose(a.frame, po, &pairs);
  optimize_pose(b.frame);
  EXPECT_EQ(pairs, 0);
  EXPECT_TRUE(a.frame.T_cam_world.isApprox(b.frame.T_cam_world, 1e-12));
}

}  // namespace
}  // namespace seamesh::tracking
