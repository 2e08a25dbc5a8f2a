#include "seamesh/render/marker_ocr.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace seamesh {
namespace {
constexpr double kOcrBandHeightPx = 100.0;
}  // namespace

cv::Rect marker_face_rect(const MarkerFace& marker, const PinholeCamera& camera, const Pose& T_world_cam) {
  const Pose T_cam_world = T_world_cam.inverse();
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const Eigen::Vector3d& c : marker.corners_world()) {
    const Eigen::Vector3d p = T_cam_world * c;
    if (p.z() <= 0) return {};
    const Eigen::Vector2d uv = camera.project_undistorted(p);
    x0 = std::min(x0, uv.x());
    y0 = std::min(y0, uv.y());
    x1 = std::max(x1, uv.x());
    y1 = std::max(y1, uv.y());
  }
  const cv::Rect r((int)std::floor(x0), (int)std::floor(y0), (int)std::ceil(x1 - std::floor(x0)) + 1,
                   (int)std::ceil(y1 - std::floor(y0)) + 1);
  return r & cv::Rect(0, 0, camera.width(), camera.height());
}

cv::Mat marker_text_for_ocr(const cv::Mat& face_bgr) {
  if (face_bgr.empty()) return {};
  const int w = face_bgr.cols, h = face_bgr.rows;
  // The checker corners (2x2 squares m/11 to m/11 + m/6 in from each side, m
  // the shorter side) are painted out first: a glyph that touches one would
  // otherwise be taken for a blob at the cut's edge.
  cv::Mat face = face_bgr.clone();
  const int m = std::min(w, h);
  const int c0 = (int)std::floor(0.085 * m), c1 = (int)std::ceil(0.265 * m);
  const cv::Scalar white = face.channels() == 3 ? cv::Scalar(255, 255, 255) : cv::Scalar(255);
  for (const int x : {c0, w - c1})
    for (const int y : {c0, h - c1}) cv::rectangle(face, cv::Rect(x, y, c1 - c0, c1 - c0), white, cv::FILLED);
  const cv::Rect band((int)std::lround(0.12 * w), (int)std::lround(0.12 * h), (int)std::lround(0.76 * w),
                      (int)std::lround(0.63 * h));
  cv::Mat grey, bin;
  const cv::Mat cut = face(band & cv::Rect(0, 0, w, h));
  if (cut.channels() == 3)
    cv::cvtColor(cut, grey, cv::COLOR_BGR2GRAY);
  else
    grey = cut.clone();
  // A fixed text size: tesseract's recogniser is trained on lines a few tens
  // of pixels high, and reads glyphs several times that size poorly.
  if (grey.rows > 0) {
    const double f = kOcrBandHeightPx / grey.rows;
    cv::resize(grey, grey, cv::Size(), f, f, f < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  }
  cv::threshold(grey, bin, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
  // Dark blobs (0) that touch the edge: flood them white from every edge pixel.
  cv::Mat ink = 255 - bin;
  cv::Mat labels;
  const int n = cv::connectedComponents(ink, labels, 8, CV_32S);
  std::vector<char> touches(n, 0);
  for (int x = 0; x < labels.cols; ++x) touches[labels.at<int>(0, x)] = touches[labels.at<int>(labels.rows - 1, x)] = 1;
  for (int y = 0; y < labels.rows; ++y) touches[labels.at<int>(y, 0)] = touches[labels.at<int>(y, labels.cols - 1)] = 1;
  for (int y = 0; y < labels.rows; ++y)
    for (int x = 0; x < labels.cols; ++x) {
      const int l = labels.at<int>(y, x);
      if (l > 0 && touches[l]) bin.at<uint8_t>(y, x) = 255;
    }
  const int pad = std::max(8, bin.rows / 4);
  cv::Mat out;
  cv::copyMakeBorder(bin, out, pad, pad, pad, pad, cv::BORDER_CONSTANT, cv::Scalar(255));
  return out;
}

}  // namespace seamesh
