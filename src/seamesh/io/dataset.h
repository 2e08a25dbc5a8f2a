#pragma once
// RGB-D dataset readers. Every reader streams frames lazily (load(i) reads
// two files), so memory does not grow with sequence length. load() checks
// every file and throws IoError naming it; it never returns an empty image.
//
// Layouts (see README "Datasets"):
//   tum    rgb.txt + depth.txt (+ groundtruth.txt), or an ORB-SLAM2-style
//          associations file (`t_rgb rgb/x.png t_depth depth/y.png`);
//          RGB and depth paired one-to-one by nearest stamp within max_dt_s
//          like TUM's associate.py. Depth: 16-bit PNG / depth_factor (5000).
//   icl    ICL-NUIM TUM-compatible: associations.txt with depth first
//          (`i depth/i.png i rgb/i.png`), ground truth *.gt.freiburg whose
//          stamps are frame indices. Depth factor 5000.
//   flsea  FLSea-VI dive folder: imgs/<ts>.tiff, depth/<ts>_SeaErra_abs_depth.tif
//          (float32 metres, 0/NaN invalid), optional seaErra/<ts>_SeaErra.tiff;
//          <ts> is unix seconds x 1e7. A dive folder nested twice is found.
//   folder rgb/ (or color/) and depth/ with the same number of images, paired
//          in sorted order; stamps = index / fps. Depth: 16-bit PNG /
//          depth_factor, or float TIFF/EXR in metres.
// Stereo layouts (frames carry `right`; depth comes from the pair in the
// pipeline):
//   euroc  EuRoC MAV: [mav0/]cam0/data.csv + cam0/data/<t_ns>.png and the
//          same for cam1, paired by equal stamp (ns). No depth.
//   stereo left/ + right/ with the same number of images, paired in sorted
//          order; optional depth/ (ground truth for `eval depth`) paired
//          the same way, optional times.txt (one stamp per line, seconds;
//          else index / fps) and groundtruth.txt (TUM).
// A tum or folder layout with a right/ folder holding an image of each
// colour image's name (seamesh synth --stereo) is an RGB-D and a stereo
// dataset at once.
//   bag    a ROS 1 bag file, read by seamesh_rosbag (src/seamesh/rosbag/) when
//          seamesh is built with ROS; it registers itself here
//          (register_file_dataset_reader), so io does not depend on ROS.
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "seamesh/core/camera.h"
#include "seamesh/core/pose.h"
#include "seamesh/core/rgbd_frame.h"
#include "seamesh/core/option_table.h"
#include "seamesh/core/settings.h"
#include "seamesh/core/staging_folder.h"

namespace seamesh {

struct DatasetOptions {
  // "auto", "tum", "icl", "flsea", "folder", "euroc", "stereo" or "bag".
  std::string format = "auto";
  // Optional ORB-SLAM2-style associations file (TUM layout).
  std::string associations;
  // Raw 16-bit depth value per metre; 0 = the format's default (5000 for TUM
  // and ICL-NUIM, 1000 for plain folders). Settings key DepthMapFactor.
  double depth_factor = 0.0;
  // Maximum RGB-depth stamp difference when associating, seconds.
  double max_dt_s = 0.02;
  // FLSea: read seaErra/ restored images instead of imgs/ when present.
  bool flsea_use_seaerra = false;
  // Frames per second for layouts without stamps (folder): Camera.fps when
  // given (core/camera_settings.h).
  double fps = 30.0;
  // ROS bags: the topics to read; empty = chosen from the bag's topics and
  // types (`seamesh bag info` says which). gt_topic may be a pose or odometry
  // topic, or /tf (then gt_frame names the child frame of the transforms).
  // right_topic: the right image of a stereo pair (depth then optional).
  std::string rgb_topic, depth_topic, right_topic, camera_info_topic, gt_topic, gt_frame;
  // Throws SettingsError-style Error on a bad value.
  void check() const;
};

// The declaration of DepthMapFactor and the Dataset.* keys.
const OptionTable<DatasetOptions>& dataset_option_table();

// Reads DepthMapFactor, Camera.fps and Dataset.* (format, associations,
// max_dt_s, flsea_use_seaerra).
DatasetOptions read_dataset_options(const Settings& s);

class Dataset {
 public:
  virtual ~Dataset() = default;
  virtual std::string format() const = 0;
  // The folder the dataset was opened from (after resolving nesting).
  virtual std::string root() const = 0;
  virtual size_t size() const = 0;
  virtual double stamp_s(size_t i) const = 0;
  // Reads frame i. Throws IoError naming the frame ("frame i: ...") and the
  // file when it is missing, unreadable, empty, or its size does not match
  // the other image.
  virtual RgbdFrame load(size_t i) const = 0;
  // Ground truth T_world_cam, when the dataset has it.
  virtual std::optional<Trajectory> ground_truth() const = 0;
  // Path of frame i's colour image relative to root(); used to write a copy
  // of the dataset with new colour images in the same layout.
  virtual std::string color_relpath(size_t i) const = 0;
  // The camera of formats with one published camera (icl); nullopt otherwise
  // (FLSea intrinsics differ per dive: settings/flsea_canyons.yaml).
  virtual std::optional<PinholeCamera> default_camera() const { return std::nullopt; }
  // Whether frames carry a right image (a stereo pair).
  virtual bool has_right() const { return false; }
  // Whether frames carry depth from the dataset (a sensor's or ground truth).
  virtual bool has_depth() const { return true; }
};

// Detects (or uses options.format) and opens a dataset. Loads the first
// frame, logs its median depth in metres and warns when it lies outside
// 0.1-20 m (a wrong DepthMapFactor is the most common mistake).
// Throws IoError naming the path when nothing usable is found.
std::unique_ptr<Dataset> open_dataset(const std::string& path, const DatasetOptions& options = {});

// A reader of datasets that are files rather than folders (a ROS bag), which
// lives in a library outside io and registers itself at start-up.
struct FileDatasetReader {
  std::string format;     // "bag": the Dataset.format value that forces it
  std::string extension;  // ".bag": files detected as this format
  // Opens the file; throws IoError naming the file (or topic) on failure.
  std::function<std::unique_ptr<Dataset>(const std::string& path, const DatasetOptions&)> open;
};
// Registers (or replaces, by format) a file reader. Not thread-safe: call it
// at start-up, before any open_dataset().
void register_file_dataset_reader(FileDatasetReader reader);

// The detected format name of `path` ("tum", "icl", "flsea", "folder"), or
// throws IoError describing what was looked for.
std::string detect_dataset_format(const std::string& path);

// Writes a copy of a dataset in the same layout with new colour images:
// every file under src.root() except the colour images is copied (depth,
// lists, ground truth), and write_color() writes the new colour image of
// frame i at the same relative path and in the same file format.
//
// The copy is built in a temporary folder beside out_dir (work_dir()) and
// only commit() puts it under out_dir, so a failure part-way never leaves a
// dataset whose lists name images that were never written: a mirror
// destroyed before commit() removes its temporary folder.
class DatasetMirror {
 public:
  // Throws IoError when the dataset is a file (a bag: no folder to mirror),
  // when out_dir is inside src.root(), or when it cannot be created.
  DatasetMirror(const Dataset& src, const std::string& out_dir);
  ~DatasetMirror();
  DatasetMirror(const DatasetMirror&) = delete;
  DatasetMirror& operator=(const DatasetMirror&) = delete;
  // Atomic write of frame i's colour image (BGR8, same size as the source).
  void write_color(size_t i, const cv::Mat& bgr) const;
  // Moves the copy to out_dir. When out_dir already exists its other files
  // are kept and the copy's files replace those of the same name. Throws
  // IoError naming the folder.
  void commit();
  const std::string& out_dir() const { return out_dir_; }
  // Where the copy is being written until commit(): other files that belong
  // with it (water.yaml, ...) go here too.
  const std::string& work_dir() const { return staging_->path(); }

 private:
  const Dataset& src_;
  std::string out_dir_;
  std::optional<StagingFolder> staging_;
};

}  // namespace seamesh
