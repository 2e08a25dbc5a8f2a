#pragma once
// ORB features in the style of ORB-SLAM: a scale pyramid, FAST corners whose
// threshold falls from ini_th_fast to min_th_fast in low-contrast cells, an
// even spread over each level (cell round-robin by response), intensity-
// centroid orientation and rBRIEF descriptors (OpenCV's rBRIEF pattern,
// computed by cv::ORB on the keypoints chosen here).
#include <opencv2/core.hpp>
#include <vector>

namespace seamesh::tracking {

struct OrbOptions {
  int n_features = 1000;      // ORBextractor.nFeatures, over all levels
  double scale_factor = 1.2;  // ORBextractor.scaleFactor, between levels
  int n_levels = 8;           // ORBextractor.nLevels
  int ini_th_fast = 20;       // ORBextractor.iniThFAST
  int min_th_fast = 7;        // ORBextractor.minThFAST, used in cells with no corner at ini_th_fast
  int cell_px = 32;           // side of the distribution cells on every level
  // Throws seamesh::SettingsError naming the key of a bad value.
  void check() const;
};

// Scale factors and the squared-sigma weights of the pyramid levels.
struct ScalePyramid {
  std::vector<double> scale;          // scale[l] = scale_factor^l
  std::vector<double> inv_sigma2;     // 1 / scale[l]^2
  double log_scale_factor = 0;
  int levels() const { return static_cast<int>(scale.size()); }
  static ScalePyramid make(int n_levels, double scale_factor);
};

class OrbExtractor {
 public:
  explicit OrbExtractor(const OrbOptions& options);
  // Detects keypoints on an 8-bit grey image. Keypoints are in level-0 pixel
  // coordinates of `gray` (distorted, as the image), with octave = level,
  // angle in degrees [0, 360) and response = FAST score. descriptors: one
  // CV_8U row of 32 bytes per keypoint. An image smaller than ~64 px gives none.
  void extract(const cv::Mat& gray, std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) const;
  const ScalePyramid& pyramid() const { return pyramid_; }
  const OrbOptions& options() const { return options_; }

 private:
  // One pyramid level's keypoints (level-0 pixel coordinates, octave =
  // level) and descriptors.
  void extract_level(const cv::Mat& level_img, int level, std::vector<cv::KeyPoint>& kps, cv::Mat& descriptors) const;
  // A level's FAST corners by grid cell (level pixels), with the
  // low-threshold pass in the cells the first pass left empty.
  std::vector<std::vector<cv::KeyPoint>> detect_cells(const cv::Mat& level_img) const;
  // Sets each keypoint's angle (intensity centroid) and its patch size.
  void orient(const cv::Mat& level_img, std::vector<cv::KeyPoint>& kps) const;

  OrbOptions options_;
  ScalePyramid pyramid_;
  std::vector<int> features_per_level_;
  std::vector<int> umax_;  // circular patch half-widths for the orientation
};

// Fraction of occupied cells of a grid (cells_x by cells_y) over the image:
// a measure of how evenly keypoints spread (used by the benchmark).
double grid_coverage(const std::vector<cv::KeyPoint>& keypoints, cv::Size image, int cells_x, int cells_y);

}  // namespace seamesh::tracking
