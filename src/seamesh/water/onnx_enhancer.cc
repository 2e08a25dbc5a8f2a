#include "seamesh/water/onnx_enhancer.h"

#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

class OnnxEnhancer final : public Enhancer {
 public:
  OnnxEnhancer(const std::string& file, const OnnxContract& c) : file_(file), c_(c) {
    try {
      net_ = cv::dnn::readNetFromONNX(file);
    } catch (const cv::Exception& e) {
      throw Error("enhance: cannot import ONNX model " + file + ": " + e.what());
    }
    if (net_.empty()) throw Error("enhance: ONNX model " + file + " imported as an empty network");
    net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  }
  std::string name() const override { return "onnx:" + file_; }
  bool needs_depth() const override { return false; }

  cv::Mat enhance(const cv::Mat& bgr, const cv::Mat& depth_m) override {
    check_enhance_input(bgr, depth_m, false, "enhance " + name());
    if (bgr.cols < c_.min_side || bgr.rows < c_.min_side)
      throw Error("enhance " + name() + ": image " + std::to_string(bgr.cols) + "x" + std::to_string(bgr.rows) +
                  " is smaller than the model's minimum side " + std::to_string(c_.min_side));
    const int m = c_.size_multiple;
    const int pw = (m - bgr.cols % m) % m, ph = (m - bgr.rows % m) % m;
    cv::Mat in = bgr;
    if (pw || ph) cv::copyMakeBorder(bgr, in, 0, ph, 0, pw, cv::BORDER_REPLICATE);
    cv::Mat blob = cv::dnn::blobFromImage(in, 1.0 / 255.0, cv::Size(), cv::Scalar(), /*swapRB=*/true,
                                          /*crop=*/false, CV_32F);
    cv::Mat out;
    try {
      net_.setInput(blob);
      out = net_.forward();
    } catch (const cv::Exception& e) {
      throw Error("enhance " + name() + ": inference failed: " + e.what());
    }
    if (out.dims != 4 || out.size[0] != 1 || out.size[1] != 3 || out.size[2] != in.rows || out.size[3] != in.cols)
      throw Error("enhance " + name() + ": the model's output is not [1,3," + std::to_string(in.rows) + "," +
                  std::to_string(in.cols) + "]; it breaks the I/O contract of onnx_enhancer.h");
    // Planes R, G, B -> interleaved BGR 8-bit.
    const int H = in.rows, W = in.cols;
    std::vector<cv::Mat> planes;
    for (int c = 2; c >= 0; --c) planes.emplace_back(H, W, CV_32F, out.ptr<float>(0, c));
    cv::Mat f, res;
    cv::merge(planes, f);
    f.convertTo(res, CV_8U, 255.0);
    if (pw || ph) res = res(cv::Rect(0, 0, bgr.cols, bgr.rows)).clone();
    return res;
  }

 private:
  std::string file_;
  OnnxContract c_;
  cv::dnn::Net net_;
};

}  // namespace

std::unique_ptr<Enhancer> make_onnx_enhancer(const std::string& model_file, const OnnxContract& contract) {
  return std::make_unique<OnnxEnhancer>(model_file, contract);
}

}  // namespace seamesh
