#pragma once
// Place recognition without a bag-of-words vocabulary: each keyframe keeps a
// tiny, blurred, zero-mean unit-norm grey thumbnail (40x30) and candidates for
// relocalisation are the keyframes whose thumbnail correlates best with the
// frame's (normalised cross-correlation, over a few pixel shifts so small
// rotations and translations still score). For the short-range relocalisation
// a tracker needs after a brief loss (the camera sees again what a recent
// keyframe saw) this is as good as a vocabulary, is cheap enough to score
// every keyframe, and needs no trained file to ship. Candidates are always verified geometrically.
#include <opencv2/core.hpp>
#include <utility>
#include <vector>

namespace seamesh::tracking {

// The 40x30 CV_32F thumbnail of an 8-bit grey image, zero mean, unit norm.
cv::Mat tiny_image(const cv::Mat& gray);

// Best normalised cross-correlation of two thumbnails over shifts of up to
// max_shift pixels, in [-1, 1].
double tiny_image_score(const cv::Mat& a, const cv::Mat& b, int max_shift = 2);

// Indices of the `k` best-scoring thumbnails in `db` for `query`, best first,
// with their scores.
std::vector<std::pair<int, double>> rank_places(const cv::Mat& query, const std::vector<cv::Mat>& db, int k);

}  // namespace seamesh::tracking
