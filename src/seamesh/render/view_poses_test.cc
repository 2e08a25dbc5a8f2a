#include "seamesh/render/view_poses.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

void expect_rotation(const Pose& T) {
  EXPECT_NEAR((T.linear().transpose() * T.linear() - Eigen::Matrix3d::Identity()).norm(), 0, 1e-9);
  EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-9);
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ViewPoses, PoseTextRoundTripsTumOrder) {
  const Pose T = parse_pose_text("1 2 3 0 0 0.7071067811865476 0.7071067811865476", "--pose");
  EXPECT_NEAR((T.translation() - Eigen::Vector3d(1, 2, 3)).norm(), 0, 1e-12);
  // 90 degrees about z: camera x maps to world y.
  EXPECT_NEAR((T.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0, 1e-9);
  const auto v = pose_to_tum(T);
  EXPECT_NEAR(v[5], 0.7071067811865476, 1e-12);
  EXPECT_NEAR(v[6], 0.7071067811865476, 1e-12);
}

TEST(ViewPoses, BadPoseTextIsNamed) {
  EXPECT_NE(error_of([] { parse_pose_text("1 2 3 0 0 0", "--pose"); }).find("--pose: 6 numbers given, expected 7"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_pose_text("1 2 x 0 0 0 1", "--pose"); }).find("'x' is not a number"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_pose_text("1 2 3 nan 0 0 1", "f.tum:4"); }).find("f.tum:4: 'nan' is not finite"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_pose_text("1 2 3 0 0 0 2", "--pose"); }).find("has norm 2.0000, not 1"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_point_text("1 2", "--from"); }).find("--from: 2 numbers given, expected 3"),
            std::string::npos);
}

TEST(ViewPoses, LookAtPutsTheTargetOnTheAxisAndUpUp) {
  const Eigen::Vector3d from(1, -2, 0.5), at(3, 1, 0.2);
  const Pose T = look_at_pose(from, at);
  expect_rotation(T);
  const Eigen::Vector3d p = T.inverse() * at;
  EXPECT_NEAR(p.x(), 0, 1e-9);
  EXPECT_NEAR(p.y(), 0, 1e-9);
  EXPECT_NEAR(p.z(), (at - from).norm(), 1e-9);
  // Default up in a z-up world: world +z appears up in the image (camera -y).
  const Eigen::Vector3d up_cam = T.linear().transpose() * Eigen::Vector3d::UnitZ();
  EXPECT_LT(up_cam.y(), -0.9);
  EXPECT_NEAR(up_cam.x(), 0, 1e-9);  // no roll
}

TEST(ViewPoses, LookAtStraightDownFallsBackAndHonoursGivenUp) {
  const Pose down = look_at_pose({0, 0, 2}, {0, 0, 0});
  expect_rotation(down);
  // Straight down z: the fallback -y appears up.
  EXPECT_LT((down.linear().transpose() * -Eigen::Vector3d::UnitY()).y(), -0.99);
  const Pose given = look_at_pose({0, 0, 2}, {0, 0, 0}, Eigen::Vector3d::UnitX());
  EXPECT_LT((given.linear().transpose() * Eigen::Vector3d::UnitX()).y(), -0.99);
  EXPECT_NE(error_of([] { look_at_pose({1, 1, 1}, {1, 1, 1}); }).find("are the same"), std::string::npos);
  EXPECT_NE(error_of([] { look_at_pose({0, 0, 2}, {0, 0, 0}, Eigen::Vector3d::UnitZ()); }).find("parallel"),
            std::string::npos);
}

MarkerFace tilted_marker() {
  MarkerFace m;
  m.label = "K7";
  m.center_world = {2, 1, 0.3};
  m.normal_world = Eigen::Vector3d(0.2, -0.1, 1).normalized();
  const Eigen::Vector3d r(1, 0.5, 0);
  m.text_right_world = (r - r.dot(m.normal_world) * m.normal_world).normalized();
  m.width_m = 0.5;
  m.height_m = 0.4;
  return m;
}

TEST(ViewPoses, FrontalMarkerViewIsCentredUprightAndAtDistance) {
  const MarkerFace m = tilted_marker();
  const Pose T = frontal_marker_pose(m, 1.2);
  expect_rotation(T);
  const Pose T_cam_world = T.inverse();
  const Eigen::Vector3d c = T_cam_world * m.center_world;
  EXPECT_NEAR(c.head<2>().norm(), 0, 1e-9);
  EXPECT_NEAR(c.z(), 1.2, 1e-9);
  // Corners: all at depth 1.2 (frontal); the first (bottom-left of the text)
  // left and below the centre in the image (x < 0, y > 0), the third right and above.
  const auto k = m.corners_world();
  for (const auto& p : k) EXPECT_NEAR((T_cam_world * p).z(), 1.2, 1e-9);
  EXPECT_NEAR((T_cam_world * k[0]).x(), -0.25, 1e-9);
  EXPECT_NEAR((T_cam_world * k[0]).y(), 0.2, 1e-9);
  EXPECT_NEAR((T_cam_world * k[2]).x(), 0.25, 1e-9);
  EXPECT_NEAR((T_cam_world * k[2]).y(), -0.2, 1e-9);
  EXPECT_THROW(frontal_marker_pose(m, 0), Error);
}

TEST(ViewPoses, MarkerInViewNeedsTheWholeFaceFacingAndInRange) {
  const MarkerFace m = tilted_marker();
  const PinholeCamera cam(640, 480, 525, 525, 319.5, 239.5);
  EXPECT_TRUE(marker_in_view(m, cam, frontal_marker_pose(m, 1.2), 10, 70));
  // Too close: the face overflows the image.
  EXPECT_FALSE(marker_in_view(m, cam, frontal_marker_pose(m, 0.2), 10, 70));
  // Out of range.
  EXPECT_FALSE(marker_in_view(m, cam, frontal_marker_pose(m, 6), 5, 70));
  // Seen from behind (camera below the face looking up at it).
  const Eigen::Vector3d below = m.center_world - 1.5 * m.normal_world;
  EXPECT_FALSE(marker_in_view(m, cam, look_at_pose(below, m.center_world), 10, 70));
  // Looking away.
  const Eigen::Vector3d above = m.center_world + 1.5 * m.normal_world;
  EXPECT_FALSE(marker_in_view(m, cam, look_at_pose(above, above + m.normal_world), 10, 70));
  // Grazing: 80 degrees off the normal is refused at a 70 degree limit, accepted at 85.
  const Eigen::Vector3d dir =
      (std::cos(80 * M_PI / 180) * m.normal_world + std::sin(80 * M_PI / 180) * m.text_right_world);
  const Pose grazing = look_at_pose(m.center_world + 3 * dir, m.center_world);
  EXPECT_FALSE(marker_in_view(m, cam, grazing, 10, 70));
  EXPECT_TRUE(marker_in_view(m, cam, grazing, 10, 85));
}

TEST(ViewPoses, MarkersCsvReadsSynthOutputAndNamesBadLines) {
  const auto dir = std::filesystem::temp_directory_path() / "seamesh_view_poses_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "markers.csv").string();
  const std::string header = "kind,label,code,x,y,z,nx,ny,nz,right_x,right_y,right_z,width_m,height_m\n";
  std::ofstream(path) << header << "box,K7,418,1.0,2.0,0.5,0,0,1,0.6,0.8,0,0.5,0.5\n"
                      << "plate,A3,007,-1,0,0.03,0.0,0.0,2.0,1,0,0,0.9,0.6\n";
  const auto m = read_markers_csv(path);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].label, "K7");
  EXPECT_EQ(m[0].code, "418");
  EXPECT_EQ(m[1].code, "007");
  EXPECT_NEAR((m[0].text_right_world - Eigen::Vector3d(0.6, 0.8, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR(m[1].normal_world.z(), 1.0, 1e-12);
  EXPECT_NEAR(m[1].height_m, 0.6, 1e-12);

  std::ofstream(path) << header << "box,K7,418,1.0,2.0,0.5,0,0,1,0.6,0.8,0,0.5\n";
  EXPECT_NE(error_of([&] { read_markers_csv(path); }).find("markers.csv:2: 13 columns, expected 14"),
            std::string::npos);
  std::ofstream(path) << header << "box,K7,418,1.0,2.0,zz,0,0,1,0.6,0.8,0,0.5,0.5\n";
  EXPECT_NE(error_of([&] { read_markers_csv(path); }).find("markers.csv:2: column 6 'zz'"), std::string::npos);
  std::ofstream(path) << header << "box,K7,418,1.0,2.0,0.5,0,0,1,0,0,1,0.5,0.5\n";
  EXPECT_NE(error_of([&] { read_markers_csv(path); }).find("not in the face's plane"), std::string::npos);
  std::ofstream(path) << "label,x\n";
  EXPECT_NE(error_of([&] { read_markers_csv(path); }).find("markers.csv:1: header"), std::string::npos);
  EXPECT_NE(error_of([&] { read_markers_csv((dir / "none.csv").string()); }).find("cannot open"), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace seamesh
