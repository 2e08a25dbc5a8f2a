#include "seamesh/tracking/place_recognition.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace seamesh::tracking {

cv::Mat tiny_image(const cv::Mat& gray) {
  cv::Mat small, f;
  cv::resize(gray, small, cv::Size(40, 30), 0, 0, cv::INTER_AREA);
  small.convertTo(f, CV_32F);
  cv::GaussianBlur(f, f, cv::Size(3, 3), 0.8);
  const cv::Scalar m = cv::mean(f);
  f -= m[0];
  const double n = cv::norm(f);
  if (n > 1e-6) f /= n;
  return f;
}

double tiny_image_score(const cv::Mat& a, const cv::Mat& b, int max_shift) {
  if (a.empty() || b.empty()) return -1;
  double best = -1;
  for (int dy = -max_shift; dy <= max_shift; ++dy)
    for (int dx = -max_shift; dx <= max_shift; ++dx) {
      const int x0 = std::max(0, dx), x1 = std::min(a.cols, a.cols + dx);
      const int y0 = std::max(0, dy), y1 = std::min(a.rows, a.rows + dy);
      double s = 0, na = 0, nb = 0;
      for (int y = y0; y < y1; ++y) {
        const float* pa = a.ptr<float>(y);
        const float* pb = b.ptr<float>(y - dy);
        for (int x = x0; x < x1; ++x) {
          s += pa[x] * pb[x - dx];
          na += pa[x] * pa[x];
          nb += pb[x - dx] * pb[x - dx];
        }
      }
      if (na > 0 && nb > 0) best = std::max(best, s / std::sqrt(na * nb));
    }
  return best;
}

std::vector<std::pair<int, double>> rank_places(const cv::Mat& query, const std::vector<cv::Mat>& db, int k) {
  std::vector<std::pair<int, double>> all;
  for (size_t i = 0; i < db.size(); ++i) all.emplace_back(static_cast<int>(i), tiny_image_score(query, db[i]));
  std::sort(all.begin(), all.end(), [](const auto& x, const auto& y) { return x.second > y.second; });
  if (static_cast<int>(all.size()) > k) all.resize(k);
  return all;
}

}  // namespace seamesh::tracking
