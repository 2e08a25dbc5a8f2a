#pragma once
// Internal: each layout reader turns a folder into a list of frames; the one
// Dataset implementation (dataset.cc) streams from that list.
#include <optional>
#include <string>
#include <vector>

#include "seamesh/core/camera.h"
#include "seamesh/core/pose.h"
#include "seamesh/io/dataset.h"

namespace seamesh::internal {

struct FrameEntry {
  double stamp_s = 0;        // colour image
  double depth_stamp_s = 0;  // depth image (= stamp_s where the format has one stamp)
  std::string color_rel, depth_rel;  // relative to root
};

struct DatasetLayout {
  std::string format;
  std::string root;
  std::vector<FrameEntry> frames;
  std::optional<Trajectory> ground_truth;
  double depth_factor = 5000.0;  // unused for float depth
  std::optional<PinholeCamera> camera;
};

// Each returns nullopt when `root` does not look like that layout, and throws
// IoError naming the file when it does but something is wrong.
std::optional<DatasetLayout> try_tum_layout(const std::string& root, const DatasetOptions& o);
std::optional<DatasetLayout> try_icl_layout(const std::string& root, const DatasetOptions& o);
std::optional<DatasetLayout> try_flsea_layout(const std::string& root, const DatasetOptions& o);
std::optional<DatasetLayout> try_folder_layout(const std::string& root, const DatasetOptions& o);

}  // namespace seamesh::internal
