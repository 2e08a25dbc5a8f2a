#pragma once
// A learned image-to-image enhancer run through OpenCV's DNN module (the
// only file of seamesh that includes opencv2/dnn.hpp is onnx_enhancer.cc).
//
// I/O contract (that of the shipped DNnet model, see
// ../shared/models/dnnet/MODEL_CARD.md; any network following it drops in):
//   input  float32 NCHW [1,3,H,W], RGB, pixel/255 in [0,1], no mean/std
//   output float32 NCHW [1,3,H,W], RGB, [0,1] (clamped here as well)
//   the full frame is run at its own size: no resize, no tiling; H and W
//   must be >= min_side (8 for DNnet's 8x8 pooling) and a multiple of
//   size_multiple (1 for DNnet). A frame whose size is not a multiple is
//   padded by edge replication and the output cropped, so geometry is kept.
//   An output of another size is an Error naming the model.
#include <memory>
#include <string>

#include "seamesh/water/enhancer.h"

namespace seamesh {

struct OnnxContract {
  int min_side = 8;
  int size_multiple = 1;
};

// Loads the model (throws Error naming the file when it cannot be read or imported).
std::unique_ptr<Enhancer> make_onnx_enhancer(const std::string& model_file, const OnnxContract& contract = {});

}  // namespace seamesh
