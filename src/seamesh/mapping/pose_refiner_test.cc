#include "seamesh/mapping/pose_refiner.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

// A room corner seen from about 1.5 m: a floor and two walls, planes
// n . x = c in the world. The depth image is ray-cast through the camera's
// distortion, so the projective association is exercised as with a real
// sensor.
struct Plane {
  Eigen::Vector3d n;
  double c;
};

PinholeCamera tum_camera() {
  return PinholeCamera(640, 480, 517.3, 516.5, 318.6, 255.3, {0.262383, -0.953104, -0.005358, 0.002628, 1.163314});
}

cv::Mat cast_depth(const std::vector<Plane>& planes, const PinholeCamera& cam, const Pose& T_world_cam) {
  cv::Mat d(cam.height(), cam.width(), CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  const Eigen::Vector3d o = T_world_cam.translation();
  for (int y = 0; y < d.rows; ++y)
    for (int x = 0; x < d.cols; ++x) {
      const Eigen::Vector3d ray_cam = cam.unproject(Eigen::Vector2d(x, y), 1.0);  // z = 1
      const Eigen::Vector3d ray = T_world_cam.linear() * ray_cam;
      double best = std::numeric_limits<double>::infinity();
      for (const Plane& p : planes) {
        const double den = p.n.dot(ray);
        if (std::abs(den) < 1e-9) continue;
        const double s = (p.c - p.n.dot(o)) / den;  // the hit is o + s ray, at depth s (ray z = 1)
        if (s > 0.1 && s < best) best = s;
      }
      if (best < 10) d.at<float>(y, x) = static_cast<float>(best);
    }
  return d;
}

std::vector<ModelPoint> sample_planes(const std::vector<Plane>& planes, const Eigen::Vector3d& centre) {
  std::vector<ModelPoint> m;
  for (const Plane& p : planes) {
    // Two in-plane axes.
    const Eigen::Vector3d a = p.n.unitOrthogonal(), b = p.n.cross(a);
    const Eigen::Vector3d o = centre - (p.n.dot(centre) - p.c) * p.n;  // the centre projected onto the plane
    for (int i = -10; i <= 10; ++i)
      for (int j = -10; j <= 10; ++j) m.push_back({o + 0.05 * i * a + 0.05 * j * b, p.n});
  }
  return m;
}

Pose perturbed(const Pose& T, const Eigen::Vector3d& dt, const Eigen::Vector3d& axis, double angle_rad) {
  Pose P = T;
  P.linear() = Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix() * T.linear();
  P.translation() += dt;
  return P;
}

double rot_err_rad(const Pose& a, const Pose& b) { return rotation_angle_rad(a.linear() * b.linear().transpose()); }

class PoseRefinerTest : public ::testing::Test {
 protected:
  // Floor z = 0, walls x = 1 and y = 1; the camera at (0.2, 0.1, 1.2)
  // looking at the corner (1, 1, 0) region.
  std::vector<Plane> corner{{{0, 0, 1}, 0.0}, {{1, 0, 0}, 1.0}, {{0, 1, 0}, 1.0}};
  PinholeCamera cam = tum_camera();
  Pose T_true = look_at({-0.3, -0.4, 1.2}, {0.8, 0.8, 0.2});

  static Pose look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
    const Eigen::Vector3d z = (target - eye).normalized();
    const Eigen::Vector3d x = z.cross(Eigen::Vector3d(0, 0, 1)).normalized();  // camera x right
    const Eigen::Vector3d y = z.cross(x);                                      // camera y down
    Pose T = Pose::Identity();
    T.linear().col(0) = x;
    T.linear().col(1) = y;
    T.linear().col(2) = z;
    T.translation() = eye;
    return T;
  }
};

TEST_F(PoseRefinerTest, RecoversAPerturbedPoseWhenTheSceneFixesAllSixDegreesOfFreedom) {
  const cv::Mat depth = cast_depth(corner, cam, T_true);
  const auto model = sample_planes(corner, {0.7, 0.7, 0.3});
  const Pose start = perturbed(T_true, {0.02, -0.015, 0.01}, {1, 2, 3}, 1.0 * M_PI / 180);
  PoseRefineOptions o;
  o.sigma_t_m = 1.0;  // a weak prior: the data decide
  o.sigma_r_rad = 1.0;
  o.iterations = 15;
  const PoseRefineResult r = refine_pose_to_model(model, depth, cam, start, o);
  ASSERT_TRUE(r.applied);
  EXPECT_GT(r.points, 300);
  EXPECT_LT((r.T_world_cam.translation() - T_true.translation()).norm(), 1e-3);
  EXPECT_LT(rot_err_rad(r.T_world_cam, T_true), 0.05 * M_PI / 180);
  EXPECT_LT(r.rms_after_m, 0.2 * r.rms_before_m);
}

TEST_F(PoseRefinerTest, AtTheTruePoseTheCorrectionIsZero) {
  const cv::Mat depth = cast_depth(corner, cam, T_true);
  const auto model = sample_planes(corner, {0.7, 0.7, 0.3});
  const PoseRefineResult r = refine_pose_to_model(model, depth, cam, T_true);
  ASSERT_TRUE(r.applied);
  // Pairs beside the corner's creases read a depth and normal mixed from two
  // planes: well under a millimetre, below any depth sensor's noise.
  EXPECT_LT(r.correction_m, 1e-3);
  EXPECT_LT(r.correction_rad, 0.05 * M_PI / 180);
}

TEST_F(PoseRefinerTest, OnASinglePlaneThePriorHoldsTheDirectionsTheDataLeaveFree) {
  // The floor alone fixes height, roll and pitch; a shift along the floor is
  // invisible to it and must stay as predicted, the height error is removed.
  const std::vector<Plane> floor{{{0, 0, 1}, 0.0}};
  const Pose T = look_at({0, 0, 1.0}, {0.5, 0.3, 0});
  const cv::Mat depth = cast_depth(floor, cam, T);
  const auto model = sample_planes(floor, {0.5, 0.3, 0});
  const Pose start = perturbed(T, {0.03, 0.02, 0.015}, {0, 0, 1}, 0.0);
  const PoseRefineResult r = refine_pose_to_model(model, depth, cam, start);
  ASSERT_TRUE(r.applied);
  const Eigen::Vector3d err = r.T_world_cam.translation() - T.translation();
  EXPECT_LT(std::abs(err.z()), 1e-3);                    // height: measured
  EXPECT_NEAR(err.x(), 0.03, 2e-3);                      // along the floor: held by the prior
  EXPECT_NEAR(err.y(), 0.02, 2e-3);
}

TEST_F(PoseRefinerTest, TheImageFixesAShiftAlongAPlaneThatTheDepthCannotSee) {
  // A textured floor: the depth fixes height, roll and pitch only; the grey
  // values of the model points against the image fix the shift along it.
  const std::vector<Plane> floor{{{0, 0, 1}, 0.0}};
  const Pose T = look_at({0, 0, 1.0}, {0.3, 0.2, 0});
  const auto texture = [](const Eigen::Vector3d& X) {
    return 128.0 + 60.0 * std::sin(2 * M_PI * X.x() / 0.08) * std::cos(2 * M_PI * X.y() / 0.08);
  };
  const cv::Mat depth = cast_depth(floor, cam, T);
  cv::Mat gray(cam.height(), cam.width(), CV_8UC1);
  for (int y = 0; y < gray.rows; ++y)
    for (int x = 0; x < gray.cols; ++x) {
      const Eigen::Vector3d X = T * (cam.unproject(Eigen::Vector2d(x, y), 1.0) * depth.at<float>(y, x));
      gray.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(texture(X));
    }
  auto model = sample_planes(floor, {0.3, 0.2, 0});
  for (ModelPoint& m : model) m.intensity = static_cast<float>(texture(m.p_world));
  const Pose start = perturbed(T, {0.01, -0.008, 0.0}, {0, 0, 1}, 0.0);
  PoseRefineOptions o;
  o.sigma_t_m = 1.0;
  o.sigma_r_rad = 1.0;
  o.iterations = 15;
  const PoseRefineResult with_image = refine_pose_to_model(model, depth, cam, start, o, gray);
  ASSERT_TRUE(with_image.applied);
  EXPECT_LT((with_image.T_world_cam.translation() - T.translation()).norm(), 2e-3);
  EXPECT_LT(rot_err_rad(with_image.T_world_cam, T), 0.1 * M_PI / 180);
  // Without the image the data leave the shift where it was predicted.
  const PoseRefineResult depth_only = refine_pose_to_model(model, depth, cam, start, o);
  EXPECT_GT((depth_only.T_world_cam.translation() - T.translation()).head<2>().norm(), 5e-3);
}

TEST_F(PoseRefinerTest, RefusesACorrectionBeyondItsLimitAndKeepsThePrediction) {
  const cv::Mat depth = cast_depth(corner, cam, T_true);
  const auto model = sample_planes(corner, {0.7, 0.7, 0.3});
  const Pose start = perturbed(T_true, {0.03, 0.0, 0.0}, {0, 0, 1}, 0.0);
  PoseRefineOptions o;
  o.sigma_t_m = 1.0;
  o.sigma_r_rad = 1.0;
  o.iterations = 15;
  o.max_step_m = 0.01;  // the 3 cm it would take are too much
  const PoseRefineResult r = refine_pose_to_model(model, depth, cam, start, o);
  EXPECT_FALSE(r.applied);
  EXPECT_TRUE(r.T_world_cam.isApprox(start));
  EXPECT_GT(r.correction_m, 0.02);
}

TEST_F(PoseRefinerTest, TooFewPairsKeepThePrediction) {
  const cv::Mat empty(cam.height(), cam.width(), CV_32F, cv::Scalar(0));
  const auto model = sample_planes(corner, {0.7, 0.7, 0.3});
  const PoseRefineResult r = refine_pose_to_model(model, empty, cam, T_true);
  EXPECT_FALSE(r.applied);
  EXPECT_EQ(r.points, 0);
  EXPECT_TRUE(r.T_world_cam.isApprox(T_true));
}

TEST_F(PoseRefinerTest, RejectsImagesOfTheWrongSizeOrType) {
  const cv::Mat small(10, 10, CV_32F, cv::Scalar(1));
  EXPECT_THROW(refine_pose_to_model({}, small, cam, T_true), Error);
  const cv::Mat depth = cast_depth(corner, cam, T_true);
  const auto model = sample_planes(corner, {0.7, 0.7, 0.3});
  EXPECT_THROW(refine_pose_to_model(model, depth, cam, T_true, {}, cv::Mat(10, 10, CV_8UC1)), Error);
  EXPECT_THROW(refine_pose_to_model(model, depth, cam, T_true, {}, cv::Mat(cam.height(), cam.width(), CV_8UC3)), Error);
  // Checked before anything is refined: also with a model too small to use.
  EXPECT_THROW(refine_pose_to_model({}, depth, cam, T_true, {}, cv::Mat(10, 10, CV_8UC1)), Error);
}

}  // namespace
}  // namespace seamesh
