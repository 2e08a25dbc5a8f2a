#include "seamesh/stereo/rectification.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

cv::Mat to_mat(const std::vector<double>& v, int rows, int cols) { return cv::Mat(v, true).reshape(1, rows).clone(); }

bool valid_distortion_count(size_t n) { return n == 4 || n == 5 || n == 8 || n == 12 || n == 14; }

// ORB-SLAM2's keys of one camera, spelled once.
struct SideKeys {
  const char *name, *width, *height, *K, *D, *R, *P;
};
const SideKeys kLeft{"left", "LEFT.width", "LEFT.height", "LEFT.K", "LEFT.D", "LEFT.R", "LEFT.P"};
const SideKeys kRight{"right", "RIGHT.width", "RIGHT.height", "RIGHT.K", "RIGHT.D", "RIGHT.R", "RIGHT.P"};

StereoCameraCalibration read_side(const Settings& s, const SideKeys& k) {
  StereoCameraCalibration c;
  c.K = to_mat(s.get_matrix(k.K, 3, 3), 3, 3);
  const std::vector<double> d = s.get_matrix(k.D, 0, 0);
  if (!valid_distortion_count(d.size()))
    throw SettingsError(fmt::format("settings '{}': key '{}' holds {} coefficients; expected 4, 5, 8, 12 or 14",
                                    s.source(), k.D, d.size()));
  c.D = to_mat(d, 1, (int)d.size());
  c.R = to_mat(s.get_matrix(k.R, 3, 3), 3, 3);
  c.P = to_mat(s.get_matrix(k.P, 3, 4), 3, 4);
  return c;
}

// R, P of both cameras from the raw pair (K, D set) and the right camera's
// pose in the left one (x_right = R x_left + T): zero disparity at infinity,
// no black border.
void rectify_raw_pair(const cv::Mat& R, const cv::Mat& T, StereoCalibration* c) {
  cv::Mat Q;
  cv::stereoRectify(c->left.K, c->left.D, c->right.K, c->right.D, c->size, R, T, c->left.R, c->right.R, c->left.P,
                    c->right.P, Q, cv::CALIB_ZERO_DISPARITY, 0.0);
}

// One camera of a EuRoC sensor.yaml: K, D, its size and T_BS (camera to body).
struct EurocCamera {
  StereoCameraCalibration calib;
  cv::Size size;
  cv::Matx44d T_BS;
};

EurocCamera read_euroc_camera(const std::string& path) {
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) throw IoError(fmt::format("EuRoC calibration '{}' cannot be opened", path));
  } catch (const cv::Exception& e) {
    throw IoError(fmt::format("EuRoC calibration '{}' does not parse: {}", path, e.msg));
  }
  auto numbers = [&](const cv::FileNode& n, const char* key, size_t count) {
    if (n.empty() || !n.isSeq())
      throw IoError(fmt::format("EuRoC calibration '{}': key '{}' is missing or not a list", path, key));
    std::vector<double> v;
    for (const auto& x : n) {
      if (!x.isReal() && !x.isInt())
        throw IoError(fmt::format("EuRoC calibration '{}': key '{}' holds a value that is not a number", path, key));
      v.push_back((double)x);
    }
    if (v.size() != count)
      throw IoError(fmt::format("EuRoC calibration '{}': key '{}' holds {} numbers, expected {}", path, key, v.size(),
                                count));
    for (double x : v)
      if (!std::isfinite(x))
        throw IoError(fmt::format("EuRoC calibration '{}': key '{}' holds a value that is not finite", path, key));
    return v;
  };
  auto text = [&](const char* key) {
    const cv::FileNode n = fs[key];
    if (n.empty() || !n.isString()) throw IoError(fmt::format("EuRoC calibration '{}': key '{}' is missing", path, key));
    return (std::string)n;
  };
  EurocCamera c;
  if (text("camera_model") != "pinhole")
    throw IoError(fmt::format("EuRoC calibration '{}': camera_model '{}' is not supported (pinhole only)", path,
                              text("camera_model")));
  if (text("distortion_model") != "radial-tangential" && text("distortion_model") != "radtan")
    throw IoError(fmt::format("EuRoC calibration '{}': distortion_model '{}' is not supported (radial-tangential "
                              "only)",
                              path, text("distortion_model")));
  const std::vector<double> res = numbers(fs["resolution"], "resolution", 2);
  if (res[0] < 1 || res[1] < 1 || res[0] != std::floor(res[0]) || res[1] != std::floor(res[1]))
    throw IoError(fmt::format("EuRoC calibration '{}': resolution [{}, {}] is not an image size", path, res[0], res[1]));
  c.size = cv::Size((int)res[0], (int)res[1]);
  const std::vector<double> in = numbers(fs["intrinsics"], "intrinsics", 4);
  if (!(in[0] > 0) || !(in[1] > 0))
    throw IoError(fmt::format("EuRoC calibration '{}': intrinsics fu {} fv {} must be positive", path, in[0], in[1]));
  c.calib.K = (cv::Mat_<double>(3, 3) << in[0], 0, in[2], 0, in[1], in[3], 0, 0, 1);
  c.calib.D = to_mat(numbers(fs["distortion_coefficients"], "distortion_coefficients", 4), 1, 4);
  const std::vector<double> t = numbers(fs["T_BS"]["data"], "T_BS.data", 16);
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 4; ++k) c.T_BS(r, k) = t[r * 4 + k];
  const cv::Matx33d Rb(t[0], t[1], t[2], t[4], t[5], t[6], t[8], t[9], t[10]);
  if (cv::norm(cv::Mat(Rb.t() * Rb - cv::Matx33d::eye())) > 1e-3 || cv::determinant(Rb) < 0 ||
      cv::norm(cv::Vec4d(t[12], t[13], t[14], t[15] - 1.0)) > 1e-9)
    throw IoError(fmt::format("EuRoC calibration '{}': T_BS is not a rigid transform", path));
  return c;
}

}  // namespace

std::optional<StereoCalibration> read_euroc_stereo_calibration(const std::string& root) {
  const std::string left_path = root + "/cam0/sensor.yaml", right_path = root + "/cam1/sensor.yaml";
  if (!std::filesystem::exists(left_path) || !std::filesystem::exists(right_path)) return std::nullopt;
  const EurocCamera l = read_euroc_camera(left_path), r = read_euroc_camera(right_path);
  if (l.size != r.size)
    throw IoError(fmt::format("EuRoC calibration: '{}' is {}x{} but '{}' is {}x{}; the cameras must match", left_path,
                              l.size.width, l.size.height, right_path, r.size.width, r.size.height));
  StereoCalibration c;
  c.size = l.size;
  c.left = l.calib;
  c.right = r.calib;
  // x_right = T_BS(right)^-1 T_BS(left) x_left.
  const cv::Matx44d T_rl = r.T_BS.inv() * l.T_BS;
  const cv::Mat R = (cv::Mat_<double>(3, 3) << T_rl(0, 0), T_rl(0, 1), T_rl(0, 2), T_rl(1, 0), T_rl(1, 1), T_rl(1, 2),
                     T_rl(2, 0), T_rl(2, 1), T_rl(2, 2));
  const cv::Mat T = (cv::Mat_<double>(3, 1) << T_rl(0, 3), T_rl(1, 3), T_rl(2, 3));
  rectify_raw_pair(R, T, &c);
  if (!(c.bf() > 0))
    throw IoError(fmt::format("EuRoC calibration in '{}': cam1 is not to the right of cam0 (bf {}); the cameras are "
                              "swapped",
                              root, c.bf()));
  return c;
}

PinholeCamera StereoCalibration::rectified_camera() const {
  const cv::Mat& P = left.P;
  return PinholeCamera(size.width, size.height, P.at<double>(0, 0), P.at<double>(1, 1), P.at<double>(0, 2),
                       P.at<double>(1, 2));
}

double StereoCalibration::bf() const { return -right.P.at<double>(0, 3); }

std::optional<StereoCalibration> read_orbslam_stereo_calibration(const Settings& s) {
  if (!s.has(kLeft.K)) return std::nullopt;
  StereoCalibration c;
  const int w = s.get_int(kLeft.width, 1, 100000), h = s.get_int(kLeft.height, 1, 100000);
  const int rw = s.get_int(kRight.width, 1, 100000), rh = s.get_int(kRight.height, 1, 100000);
  if (rw != w || rh != h)
    throw SettingsError(fmt::format("settings '{}': LEFT is {}x{} but RIGHT is {}x{}; the cameras must match",
                                    s.source(), w, h, rw, rh));
  c.size = cv::Size(w, h);
  c.left = read_side(s, kLeft);
  c.right = read_side(s, kRight);
  if (!(c.bf() > 0))
    throw SettingsError(fmt::format("settings '{}': key 'RIGHT.P' must hold -bf (< 0) at row 0, column 3, got {}",
                                    s.source(), c.right.P.at<double>(0, 3)));
  return c;
}

StereoCalibration read_opencv_stereo_calibration(const std::string& path, cv::Size size) {
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ))
      throw IoError(fmt::format("stereo calibration '{}' cannot be opened", path));
  } catch (const cv::Exception& e) {
    throw IoError(fmt::format("stereo calibration '{}' does not parse: {}", path, e.msg));
  }
  auto read = [&](std::initializer_list<const char*> names, int rows, int cols, bool required) {
    for (const char* n : names) {
      cv::Mat m;
      if (fs[n].empty()) continue;
      try {
        fs[n] >> m;
      } catch (const cv::Exception& e) {
        throw IoError(fmt::format("stereo calibration '{}': key '{}' is not a matrix: {}", path, n, e.msg));
      }
      m.convertTo(m, CV_64F);
      if ((rows > 0 && m.rows != rows) || (cols > 0 && m.cols != cols))
        throw IoError(fmt::format("stereo calibration '{}': key '{}' is {}x{}, expected {}x{}", path, n, m.rows,
                                  m.cols, rows, cols));
      return m;
    }
    if (required)
      throw IoError(fmt::format("stereo calibration '{}': key '{}' is missing", path, *names.begin()));
    return cv::Mat();
  };
  StereoCalibration c;
  if (!fs["image_width"].empty() && !fs["image_height"].empty())
    size = cv::Size((int)fs["image_width"], (int)fs["image_height"]);
  if (size.width <= 0 || size.height <= 0)
    throw IoError(fmt::format("stereo calibration '{}': no image size (image_width / image_height)", path));
  c.size = size;
  c.left.K = read({"K1", "M1", "cameraMatrix1"}, 3, 3, true);
  c.left.D = read({"D1", "distCoeffs1"}, 0, 0, true).reshape(1, 1);
  c.right.K = read({"K2", "M2", "cameraMatrix2"}, 3, 3, true);
  c.right.D = read({"D2", "distCoeffs2"}, 0, 0, true).reshape(1, 1);
  for (const cv::Mat* d : {&c.left.D, &c.right.D})
    if (!valid_distortion_count(d->total()))
      throw IoError(fmt::format("stereo calibration '{}': distortion holds {} coefficients", path, d->total()));
  c.left.R = read({"R1"}, 3, 3, false);
  c.right.R = read({"R2"}, 3, 3, false);
  c.left.P = read({"P1"}, 3, 4, false);
  c.right.P = read({"P2"}, 3, 4, false);
  if (c.left.R.empty() || c.right.R.empty() || c.left.P.empty() || c.right.P.empty())
    rectify_raw_pair(read({"R"}, 3, 3, true), read({"T"}, 0, 0, true).reshape(1, 3), &c);
  if (!(c.bf() > 0))
    throw IoError(fmt::format("stereo calibration '{}': the right camera is not to the right of the left one "
                              "(P2(0,3) = {}); swap the cameras",
                              path, c.right.P.at<double>(0, 3)));
  return c;
}

std::vector<OptionDoc> stereo_calibration_option_docs() {
  std::vector<OptionDoc> out;
  for (const SideKeys* k : {&kLeft, &kRight}) {
    const std::string cam = k->name;
    auto doc = [&](const char* key, const char* kind, const char* range, const char* unit, const std::string& text) {
      OptionDoc d;
      d.key = key;
      d.kind = kind;
      d.range = range;
      d.unit = unit;
      d.doc = text;
      out.push_back(d);
    };
    doc(k->width, "int", "at least 1", "px",
        "ORB-SLAM2 stereo rectification (read when LEFT.K is given): the " + cam + " raw image width.");
    doc(k->height, "int", "at least 1", "px", "The " + cam + " raw image height.");
    doc(k->K, "matrix", "3x3", "px", "The " + cam + " camera's raw intrinsics.");
    doc(k->D, "matrix", "1x4, 5, 8, 12 or 14", "-", "The " + cam + " camera's OpenCV distortion coefficients.");
    doc(k->R, "matrix", "3x3", "-", "The " + cam + " camera's rectifying rotation.");
    doc(k->P, "matrix", "3x4", "px",
        "The " + cam + " rectified projection" +
            (k == &kLeft ? "; `Camera.fx` .. `Camera.cy` must equal its intrinsics."
                         : "; row 0, column 3 holds -bf (`Camera.bf`)."));
  }
  return out;
}

StereoRectifier::StereoRectifier(const StereoCalibration& c) : size_(c.size) {
  cv::initUndistortRectifyMap(c.left.K, c.left.D, c.left.R, c.left.P, size_, CV_16SC2, lx_, ly_);
  cv::initUndistortRectifyMap(c.right.K, c.right.D, c.right.R, c.right.P, size_, CV_16SC2, rx_, ry_);
}

void StereoRectifier::rectify(const cv::Mat& left, const cv::Mat& right, cv::Mat* left_rect,
                              cv::Mat* right_rect) const {
  if (left.size() != size_ || right.size() != size_)
    throw Error(fmt::format("stereo pair is {}x{} / {}x{} but the calibration is for {}x{}", left.cols, left.rows,
                            right.cols, right.rows, size_.width, size_.height));
  cv::remap(left, *left_rect, lx_, ly_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::remap(right, *right_rect, rx_, ry_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
}

}  // namespace seamesh
