#include "seamesh/mapping/point_sampler.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <set>

#include "seamesh/core/error.h"
#include "seamesh/mapping/synthetic_plane_test_util.h"

namespace seamesh {
namespace {

// The fused response against OpenCV's three passes, on noise (every
// pixel a corner of some strength), on a smooth ramp with a few steps, and
// at odd sizes (the reflect-101 borders on every side).
TEST(PointSampler, FusedCornerResponseIsOpenCvs) {
  cv::RNG rng(3);
  for (const cv::Size size : {cv::Size(320, 240), cv::Size(37, 23), cv::Size(2, 2), cv::Size(5, 3)}) {
    for (int kind = 0; kind < 2; ++kind) {
      cv::Mat g(size, CV_8UC1);
      if (kind == 0) {
        rng.fill(g, cv::RNG::UNIFORM, 0, 256);
      } else {
        for (int y = 0; y < g.rows; ++y)
          for (int x = 0; x < g.cols; ++x) g.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(2 * x + y + ((x / 7 + y / 5) % 2) * 60);
      }
      cv::Mat ours, ref;
      double mx = 0, sharp = 0;
      corner_min_eigen_3x3(g, ours, &mx, &sharp);
      cv::cornerMinEigenVal(g, ref, 3, 3);
      double ref_max = 0;
      cv::minMaxLoc(ref, nullptr, &ref_max);
      cv::Mat lap;
      cv::Laplacian(g, lap, CV_16S, 1);
      const double ref_sharp = cv::mean(cv::abs(lap))[0];
      ASSERT_EQ(ours.size(), ref.size());
      ASSERT_EQ(ours.type(), CV_32F);
      const double tol = 1e-5 * std::max(1.0, ref_max);
      EXPECT_LE(cv::norm(ours, ref, cv::NORM_INF), tol) << size << " kind " << kind;
      EXPECT_NEAR(mx, ref_max, tol) << size << " kind " << kind;
      EXPECT_NEAR(sharp, ref_sharp, 1e-9 * std::max(1.0, ref_sharp)) << size << " kind " << kind;
    }
  }
  cv::Mat out;
  double a = 0, b = 0;
  EXPECT_THROW(corner_min_eigen_3x3(cv::Mat(4, 4, CV_8UC3), out, &a, &b), Error);
  EXPECT_THROW(corner_min_eigen_3x3(cv::Mat(1, 4, CV_8UC1), out, &a, &b), Error);
}

TEST(PointSampler, CornersAreSpreadAndAvoidOccupiedPoints) {
  const PinholeCamera cam(640, 480, 520, 520, 320, 240);
  const auto f = testutil::render_plane(cam, Pose::Identity(), 1.0);
  MappingOptions o;
  const CornerImage ci = compute_corner_image(f.color, o);
  EXPECT_GT(ci.max_response, 0);
  EXPECT_GT(ci.sharpness, 0);
  const std::vector<Eigen::Vector2d> occupied = {{320, 240}, {100, 100}};
  const auto pts = select_corners(ci, occupied, o);
  ASSERT_GT(pts.size(), 100u);
  EXPECT_LE(static_cast<int>(pts.size()), o.gftt_max_points);
  for (size_t i = 0; i < pts.size(); ++i) {
    for (const auto& q : occupied) EXPECT_GE((pts[i] - q).norm(), o.min_dist_to_projected_px);
    for (size_t j = i + 1; j < pts.size(); ++j) EXPECT_GE((pts[i] - pts[j]).norm(), o.gftt_min_distance_px);
  }
  // Spread: every quarter of the image has corners.
  int q[4] = {0, 0, 0, 0};
  for (const auto& p : pts) ++q[(p.x() >= 320) + 2 * (p.y() >= 240)];
  for (int k = 0; k < 4; ++k) EXPECT_GT(q[k], static_cast<int>(pts.size()) / 8);
}

TEST(PointSampler, FlatImageHasNoCorners) {
  cv::Mat flat(120, 160, CV_8UC3, cv::Scalar(90, 90, 90));
  MappingOptions o;
  EXPECT_TRUE(select_corners(compute_corner_image(flat, o), {}, o).empty());
  EXPECT_THROW(compute_corner_image(cv::Mat(), o), Error);
}

// A printed marker: a few letters on a background of one flat colour. Its
// background has no corner response at all, yet it needs vertices (else its
// triangles are too long for eq. 1-2 and it is left as holes): fill points
// cover it, fill_spacing_px apart, as they cover weakly textured areas.
TEST(PointSampler, FillPointsCoverAPerfectlyFlatBackground) {
  cv::Mat img(240, 320, CV_8UC3, cv::Scalar(40, 200, 240));
  cv::putText(img, "E3", {20, 200}, cv::FONT_HERSHEY_SIMPLEX, 5.0, cv::Scalar(0, 0, 0), 12);
  MappingOptions o;
  const CornerImage ci = compute_corner_image(img, o);
  ASSERT_GT(ci.max_response, 0);
  const auto pts = select_corners(ci, {}, o);
  // Every 40 x 40 block of the image has a point within fill_spacing_px + one response cell of its centre.
  const double reach = o.fill_spacing_px + o.gftt_min_distance_px;
  for (int by = 20; by < img.rows; by += 40)
    for (int bx = 20; bx < img.cols; bx += 40) {
      double nearest = 1e9;
      for (const auto& p : pts) nearest = std::min(nearest, (p - Eigen::Vector2d(bx, by)).norm());
      EXPECT_LE(nearest, reach) << "no point near (" << bx << ", " << by << ")";
    }
  for (size_t i = 0; i < pts.size(); ++i)
    for (size_t j = i + 1; j < pts.size(); ++j) EXPECT_GE((pts[i] - pts[j]).norm(), o.gftt_min_distance_px);
}

// Mapping.sample_silhouettes: a surface 1 m away whose edge (x = 299.5)
// stands in front of a surface 2 m away, textured on both sides. Samples lie
// along the near side of the edge, every few cells, at the near depth, even
// beside projected window vertices of the far surface; the depth of a
// sample whose window spans the edge is the near surface's.
TEST(PointSampler, SilhouetteSamplesLieOnTheNearSideOfADepthEdge) {
  const PinholeCamera cam(640, 480, 520, 520, 320, 240);
  const auto f = testutil::render_plane(cam, Pose::Identity(), 1.0);
  cv::Mat depth(480, 640, CV_32F, cv::Scalar(2.0f));
  depth(cv::Rect(0, 0, 300, 480)).setTo(1.0f);
  // Window vertices of the far surface, 3 px beyond the edge, every 10 rows.
  std::vector<Eigen::Vector2d> occupied;
  std::vector<double> occupied_z;
  for (int y = 5; y < 480; y += 10) {
    occupied.emplace_back(303, y);
    occupied_z.push_back(2.0);
  }
  const CornerImage ci = compute_corner_image(f.color, MappingOptions());
  for (bool on : {false, true}) {
    MappingOptions o;
    o.sample_silhouettes = on;
    const auto pts = select_corners(ci, occupied, o, &occupied_z, &depth);
    // Rows (in bands of 3 cells) with a sample within 4 px of the edge, on the near side.
    std::set<int> bands;
    for (const auto& p : pts) {
      if (p.x() > 295.5 && p.x() < 300) bands.insert(static_cast<int>(p.y() / 30));
      for (size_t i = 0; i < occupied.size(); ++i)
        if (p.x() >= 300) {
          EXPECT_GE((p - occupied[i]).norm(), o.min_dist_to_projected_px) << "a far-side sample by a far vertex";
        }
    }
    if (on) {
      EXPECT_GE(bands.size(), 15u);  // of 16
    } else {
      EXPECT_LE(bands.size(), 3u);
    }
    Eigen::Vector2d px(300, 100);  // the first far pixel: its window spans the edge
    double z = 0;
    const DepthVerdict v = foreground_depth(depth, &px, o, &z);
    if (on) {
      ASSERT_EQ(v, DepthVerdict::kOk);
      EXPECT_NEAR(z, 1.0, 1e-6);
      EXPECT_LT(px.x(), 299.5);  // moved onto the near surface
      EXPECT_NEAR(px.y(), 100, 1e-9);
    } else {
      EXPECT_EQ(v, DepthVerdict::kEdge);
    }
  }
}

TEST(PointSampler, RobustDepthRejectsHolesAndEdges) {
  MappingOptions o;
  cv::Mat d(50, 50, CV_32F, cv::Scalar(1.5f));
  d.at<float>(10, 10) = 9.0f;  // a flying pixel, as at Kinect depth edges: treated as an edge
  double z = 0;
  ASSERT_EQ(robust_depth(d, {10, 10}, o, &z), DepthVerdict::kEdge);  // spread 7.5 m > edge threshold
  d.at<float>(10, 10) = 1.51f;
  ASSERT_EQ(robust_depth(d, {10, 10}, o, &z), DepthVerdict::kOk);
  EXPECT_NEAR(z, 1.5, 1e-6);
  // A depth step: left half 1 m, right half 2 m.
  d(cv::Rect(25, 0, 25, 50)).setTo(2.0f);
  EXPECT_EQ(robust_depth(d, {25, 20}, o, &z), DepthVerdict::kEdge);
  EXPECT_EQ(robust_depth(d, {35, 20}, o, &z), DepthVerdict::kOk);
  EXPECT_NEAR(z, 2.0, 1e-6);
  // Mostly missing depth.
  d(cv::Rect(0, 30, 50, 20)).setTo(std::nan(""));
  EXPECT_EQ(robust_depth(d, {10, 31}, o, &z), DepthVerdict::kInvalid);
  // Outside the image counts as missing: at the corner only 9 of 25 are inside.
  EXPECT_EQ(robust_depth(d, {0, 0}, o, &z), DepthVerdict::kInvalid);
  EXPECT_EQ(robust_depth(d, {3, 3}, o, &z), DepthVerdict::kOk);
  // Out of the valid range counts as missing.
  d.setTo(50.0f);
  EXPECT_EQ(robust_depth(d, {20, 20}, o, &z), DepthVerdict::kInvalid);
}

}  // namespace
}  // namespace seamesh
