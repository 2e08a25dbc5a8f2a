#include "seamesh/render/marker_ocr.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

namespace seamesh {
namespace {

TEST(MarkerOcr, FaceRectOfAFrontalViewIsCentredWithTheFaceSize) {
  MarkerFace m;
  m.center_world = {1, 2, 0.5};
  m.width_m = 0.6;
  m.height_m = 0.4;
  const PinholeCamera cam(640, 480, 500, 500, 319.5, 239.5);
  const cv::Rect r = marker_face_rect(m, cam, frontal_marker_pose(m, 1.0));
  // 0.6 m at 1 m with fx 500: 300 px wide, 200 px high, centred.
  EXPECT_NEAR(r.width, 301, 1);
  EXPECT_NEAR(r.height, 201, 1);
  EXPECT_NEAR(r.x + 0.5 * r.width, 320, 1);
  EXPECT_NEAR(r.y + 0.5 * r.height, 240, 1);
  // Behind the camera: empty.
  Pose back = frontal_marker_pose(m, 1.0);
  back.linear() = -back.linear();
  back.linear().col(0) = -back.linear().col(0);  // keep det +1, look away
  EXPECT_EQ(marker_face_rect(m, cam, back).area(), 0);
}

TEST(MarkerOcr, TextBandIsBlackTextOnWhiteWithoutFrame) {
  // A printed face: orange ground, thick black frame, corner squares, a label.
  cv::Mat face(200, 300, CV_8UC3, cv::Scalar(30, 120, 240));
  cv::rectangle(face, cv::Rect(0, 0, 300, 200), cv::Scalar(15, 15, 15), 18);
  cv::rectangle(face, cv::Rect(18, 18, 30, 30), cv::Scalar(15, 15, 15), cv::FILLED);
  cv::putText(face, "K7", cv::Point(95, 125), cv::FONT_HERSHEY_DUPLEX, 2.5, cv::Scalar(12, 12, 12), 6);
  const cv::Mat out = marker_text_for_ocr(face);
  ASSERT_EQ(out.type(), CV_8UC1);
  // Fixed height: 100 px of band plus a quarter of it above and below.
  EXPECT_EQ(out.rows, 150);
  // Only 0 and 255.
  EXPECT_EQ(cv::countNonZero((out != 0) & (out != 255)), 0);
  // A white margin all round (the frame and the corner square are gone).
  const int pad = 25;
  const cv::Mat inner = out(cv::Rect(pad, pad, out.cols - 2 * pad, out.rows - 2 * pad));
  EXPECT_EQ(cv::countNonZero(out == 0) - cv::countNonZero(inner == 0), 0);
  // The label's ink is there: a few percent of the band.
  const double ink = cv::countNonZero(inner == 0) / (double)inner.total();
  EXPECT_GT(ink, 0.05);
  EXPECT_LT(ink, 0.5);
  EXPECT_TRUE(marker_text_for_ocr(cv::Mat()).empty());
}

}  // namespace
}  // namespace seamesh
