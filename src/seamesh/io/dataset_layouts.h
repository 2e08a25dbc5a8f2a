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
  std::string color_rel, depth_rel;  // relative to root; depth_rel empty: no depth
  std::string right_rel;             // stereo: the right image; empty otherwise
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
// Stereo layouts (stereo_layout.cc): EuRoC (cam0/ + cam1/ with data.csv,
// optionally under mav0/) and a plain left/ + right/ folder.
std::optional<DatasetLayout> try_euroc_layout(const std::string& root, const DatasetOptions& o);
std::optional<DatasetLayout> try_stereo_folder_layout(const std::string& root, const DatasetOptions& o);
// Adds right_rel to every frame of an RGB-D layout whose colour image
// `<dir>/<name>` has a `right/<name>` beside it (seamesh synth --stereo);
// nothing when there is no right/ folder. Throws IoError naming the first
// colour image without a right one when some have one and some not.
void attach_right_images(DatasetLayout* L);

}  // namespace seamesh::internal
