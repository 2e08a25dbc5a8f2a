#include "seamesh/io/dataset.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <opencv2/imgcodecs.hpp>
#include <unistd.h>

#include "seamesh/core/atomic_file.h"
#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/io/dataset_layouts.h"
#include "seamesh/io/depth_image.h"

namespace fs = std::filesystem;

namespace seamesh {
namespace {

using internal::DatasetLayout;

class ListDataset final : public Dataset {
 public:
  explicit ListDataset(DatasetLayout layout) : L_(std::move(layout)) {}
  std::string format() const override { return L_.format; }
  std::string root() const override { return L_.root; }
  size_t size() const override { return L_.frames.size(); }
  double stamp_s(size_t i) const override { return entry(i).stamp_s; }
  std::optional<Trajectory> ground_truth() const override { return L_.ground_truth; }
  std::string color_relpath(size_t i) const override { return entry(i).color_rel; }
  std::optional<PinholeCamera> default_camera() const override { return L_.camera; }
  bool has_right() const override { return !L_.frames.empty() && !L_.frames[0].right_rel.empty(); }
  bool has_depth() const override { return !L_.frames.empty() && !L_.frames[0].depth_rel.empty(); }

  RgbdFrame load(size_t i) const override {
    const auto& e = entry(i);
    RgbdFrame f;
    f.index = (int)i;
    f.stamp_s = e.stamp_s;
    f.depth_stamp_s = e.depth_stamp_s;
    f.color_path = (fs::path(L_.root) / e.color_rel).string();
    if (!e.depth_rel.empty()) f.depth_path = (fs::path(L_.root) / e.depth_rel).string();
    if (!e.right_rel.empty()) f.right_path = (fs::path(L_.root) / e.right_rel).string();
    try {
      f.color = load_color_image(f.color_path);
      if (!f.right_path.empty()) f.right = load_color_image(f.right_path);
      if (!f.depth_path.empty()) f.depth_m = load_depth_image(f.depth_path, L_.depth_factor);
      else f.depth_m = cv::Mat(f.color.size(), CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
    } catch (const IoError& e) {
      throw IoError(fmt::format("frame {}: {}", i, e.what()));
    }
    if (!f.right.empty() && f.right.size() != f.color.size())
      throw IoError(fmt::format("frame {}: left '{}' is {}x{} but right '{}' is {}x{}", i, f.color_path, f.color.cols,
                                f.color.rows, f.right_path, f.right.cols, f.right.rows));
    if (f.color.size() != f.depth_m.size())
      throw IoError(fmt::format("frame {}: colour '{}' is {}x{} but depth '{}' is {}x{}", i, f.color_path,
                                f.color.cols, f.color.rows, f.depth_path, f.depth_m.cols, f.depth_m.rows));
    return f;
  }

 private:
  const internal::FrameEntry& entry(size_t i) const {
    if (i >= L_.frames.size())
      throw Error(fmt::format("dataset '{}': frame {} out of range (size {})", L_.root, i, L_.frames.size()));
    return L_.frames[i];
  }
  DatasetLayout L_;
};

std::optional<DatasetLayout> try_format(const std::string& format, const std::string& root, const DatasetOptions& o) {
  if (format == "tum") return internal::try_tum_layout(root, o);
  if (format == "icl") return internal::try_icl_layout(root, o);
  if (format == "flsea") return internal::try_flsea_layout(root, o);
  if (format == "folder") return internal::try_folder_layout(root, o);
  if (format == "euroc") return internal::try_euroc_layout(root, o);
  if (format == "stereo") return internal::try_stereo_folder_layout(root, o);
  throw Error(fmt::format("unknown dataset format '{}' (expected auto, tum, icl, flsea, folder, euroc, stereo or bag)",
                          format));
}

// An RGB-D layout that also has right/ images is a stereo dataset too.
std::optional<DatasetLayout> try_layout(const std::string& format, const std::string& root, const DatasetOptions& o) {
  auto L = try_format(format, root, o);
  if (L && (format == "tum" || format == "folder")) internal::attach_right_images(&*L);
  return L;
}

const char* kDetectOrder[] = {"icl", "tum", "flsea", "folder", "euroc", "stereo"};
const char* kLookedFor =
    "rgb.txt + depth.txt (TUM), associations.txt (ICL-NUIM), imgs/ + depth/ (FLSea), rgb/ + depth/ (folder), "
    "cam0/data.csv + cam1/data.csv (EuRoC), left/ + right/ (stereo)";

}  // namespace

const OptionTable<DatasetOptions>& dataset_option_table() {
  using D = DatasetOptions;
  using R = OptionRange;
  static const OptionTable<D> table = [] {
    OptionTable<D> t("Camera and dataset", "");
    t.real("DepthMapFactor", &D::depth_factor, R::closed(0, 1e7), "raw units per m",
           "Divides 16-bit depth to get metres; 0 = the format's default (5000 for `tum` and `icl`, 1000 for "
           "`folder`). Float depth (FLSea, float TIFF/EXR) ignores it. Check it first when the logged median "
           "depth looks wrong.");
    t.choice("Dataset.format", &D::format, {"auto", "tum", "icl", "flsea", "folder", "euroc", "stereo", "bag"},
             "Forces the layout instead of detecting it (detection tries icl, tum, flsea, folder, euroc, stereo "
             "in that order for a folder; a `.bag` file is a ROS bag). Same as `--format`.");
    t.text("Dataset.associations", &D::associations, "path",
           "`tum` only: an ORB-SLAM2 associations file (`t_rgb rgb t_depth depth`), relative to the dataset "
           "root or absolute, used instead of rgb.txt/depth.txt.");
    t.real("Dataset.max_dt_s", &D::max_dt_s, R::left_open(0, 10), "s",
           "The largest RGB-to-depth stamp difference allowed when pairing TUM rgb.txt with depth.txt.");
    t.flag("Dataset.flsea_use_seaerra", &D::flsea_use_seaerra,
           "FLSea: read the restored `seaErra/` images instead of `imgs/` when that folder exists.");
    t.text("Dataset.rgb_topic", &D::rgb_topic, "topic",
           "`bag` only: the colour topic (`sensor_msgs/Image` rgb8, bgr8 or mono8, or `CompressedImage`); "
           "empty = the bag's image topic named rgb or color. Same as `--rgb-topic`.");
    t.text("Dataset.depth_topic", &D::depth_topic, "topic",
           "`bag` only: the depth topic (`sensor_msgs/Image` 16UC1 in mm or 32FC1 in m, or a compressedDepth "
           "`CompressedImage`); empty = the bag's image topic named depth. Same as `--depth-topic`.");
    t.text("Dataset.right_topic", &D::right_topic, "topic",
           "`bag` only: the right image of a stereo pair (`sensor_msgs/Image` or `CompressedImage`, rectified or "
           "with StereoDepth calibration); the colour topic is then the left image and a depth topic is "
           "optional. Empty = an image topic named right, if the bag has one. Same as `--right-topic`.");
    t.text("Dataset.camera_info_topic", &D::camera_info_topic, "topic",
           "`bag` only: the `sensor_msgs/CameraInfo` topic that gives the camera when the settings have no "
           "Camera.* keys; empty = the one beside the colour topic. Same as `--camera-info-topic`.");
    t.text("Dataset.gt_topic", &D::gt_topic, "topic",
           "`bag` only: ground truth from a `geometry_msgs/PoseStamped` or `nav_msgs/Odometry` topic, or "
           "`/tf`; empty = such a pose topic if the bag has one, else none. Same as `--gt-topic`.");
    t.text("Dataset.gt_frame", &D::gt_frame, "frame",
           "`bag` with ground truth from `/tf`: the child frame of the transforms to use (parent = world); "
           "empty = the most frequent parent-child pair.");
    t.cross_check([](const D& o) {
      if (!(o.fps > 0)) throw SettingsError(fmt::format("key 'Camera.fps' must be above 0, got {}", o.fps));
    });
    return t;
  }();
  return table;
}

void DatasetOptions::check() const { dataset_option_table().check(*this); }

DatasetOptions read_dataset_options(const Settings& s) {
  DatasetOptions o = dataset_option_table().read(s);
  const double fps = read_camera_timing(s).fps;
  if (fps > 0) o.fps = fps;
  return o;
}

namespace {

std::vector<FileDatasetReader>& file_readers() {
  static std::vector<FileDatasetReader> readers;
  return readers;
}

// The registered reader for a file: by forced format, else by extension.
// Throws IoError naming the file when there is none.
const FileDatasetReader& file_reader_for(const std::string& path, const std::string& format) {
  const std::string ext = fs::path(path).extension().string();
  for (const auto& r : file_readers())
    if (format == "auto" ? r.extension == ext : r.format == format) return r;
  if (format == "bag" || ext == ".bag")
    throw IoError(fmt::format("'{}' is a ROS bag, but this seamesh was built without ROS (configure with "
                              "-DSEAMESH_WITH_ROS=ON after scripts/install-deps.sh)",
                              path));
  throw IoError(fmt::format("dataset '{}' is a file that is not a ROS bag (.bag); a dataset is a folder: "
                            "looked for {}",
                            path, kLookedFor));
}

// Logs the first frame's median depth and warns when it is implausible.
void check_first_frame(const Dataset& ds) {
  const RgbdFrame first = ds.load(0);
  if (!ds.has_depth()) {
    spdlog::info("dataset '{}': {} layout, {} stereo pairs, {}x{}{}", ds.root(), ds.format(), ds.size(),
                 first.color.cols, first.color.rows, ds.ground_truth() ? ", with ground truth" : "");
    return;
  }
  const double med = median_depth_m(first.depth_m);
  spdlog::info("dataset '{}': {} layout, {} frames{}, {}x{}, first frame median depth {:.3f} m{}", ds.root(),
               ds.format(), ds.size(), ds.has_right() ? " (stereo pairs with depth)" : "", first.color.cols,
               first.color.rows, med, ds.ground_truth() ? ", with ground truth" : "");
  if (!std::isfinite(med))
    spdlog::warn("dataset '{}': the first frame ({}) has no valid depth", ds.root(), first.depth_path);
  else if (med < 0.1 || med > 20.0)
    spdlog::warn("dataset '{}': first frame median depth {:.3f} m is outside 0.1-20 m; is DepthMapFactor right?",
                 ds.root(), med);
}

}  // namespace

void register_file_dataset_reader(FileDatasetReader reader) {
  for (auto& r : file_readers())
    if (r.format == reader.format) {
      r = std::move(reader);
      return;
    }
  file_readers().push_back(std::move(reader));
}

std::string detect_dataset_format(const std::string& path) {
  if (fs::is_regular_file(path)) return file_reader_for(path, "auto").format;
  if (!fs::is_directory(path)) throw IoError(fmt::format("dataset '{}' is not a folder", path));
  DatasetOptions o;
  for (const char* f : kDetectOrder)
    if (try_layout(f, path, o)) return f;
  throw IoError(fmt::format("'{}' is not a dataset seamesh knows; looked for {}", path, kLookedFor));
}

std::unique_ptr<Dataset> open_dataset(const std::string& path, const DatasetOptions& o) {
  o.check();
  if (fs::is_regular_file(path)) {
    std::unique_ptr<Dataset> ds = file_reader_for(path, o.format).open(path, o);
    if (ds->size() == 0) throw IoError(fmt::format("dataset '{}' holds no frames", path));
    check_first_frame(*ds);
    return ds;
  }
  if (o.format == "bag") throw IoError(fmt::format("dataset '{}' is not a bag file (Dataset.format bag)", path));
  if (!fs::is_directory(path)) throw IoError(fmt::format("dataset '{}' is not a folder", path));
  std::optional<DatasetLayout> L;
  if (o.format == "auto") {
    for (const char* f : kDetectOrder)
      if ((L = try_layout(f, path, o))) break;
    if (!L) throw IoError(fmt::format("'{}' is not a dataset seamesh knows; looked for {}", path, kLookedFor));
  } else {
    L = try_layout(o.format, path, o);
    if (!L) throw IoError(fmt::format("'{}' does not have the {} layout; looked for {}", path, o.format, kLookedFor));
  }
  if (L->frames.empty()) throw IoError(fmt::format("dataset '{}' holds no frames", path));
  auto ds = std::make_unique<ListDataset>(std::move(*L));
  check_first_frame(*ds);
  return ds;
}

namespace {

// Every file under `root` except the dataset's colour images, copied to `out`.
// Folders that are symbolic links (a depth/ linked to another copy of the
// sequence) are followed, each real folder once, so a link back up does not loop.
void copy_dataset_files(const Dataset& src, const fs::path& root, const fs::path& out) {
  std::set<std::string> colors;
  for (size_t i = 0; i < src.size(); ++i) colors.insert(fs::path(src.color_relpath(i)).lexically_normal().string());
  std::set<fs::path> visited{fs::canonical(root)};
  for (auto it = fs::recursive_directory_iterator(root, fs::directory_options::follow_directory_symlink);
       it != fs::recursive_directory_iterator(); ++it) {
    const fs::path rel = it->path().lexically_relative(root);
    if (it->is_directory()) {
      if (!visited.insert(fs::canonical(it->path())).second) {
        it.disable_recursion_pending();
        continue;
      }
      ensure_directory((out / rel).string());
      continue;
    }
    if (colors.count(rel.lexically_normal().string())) continue;
    std::error_code ec;
    fs::copy_file(it->path(), out / rel, fs::copy_options::overwrite_existing, ec);
    if (ec) throw IoError(fmt::format("cannot copy '{}' to '{}': {}", it->path().string(), (out / rel).string(),
                                      ec.message()));
    // ../shared is read-only; keep copies writable for the user.
    fs::permissions(out / rel, fs::perms::owner_write, fs::perm_options::add, ec);
  }
}

}  // namespace

DatasetMirror::DatasetMirror(const Dataset& src, const std::string& out_dir) : src_(src), out_dir_(out_dir) {
  // Check before creating anything: the input must stay untouched.
  if (!fs::is_directory(src.root()))
    throw IoError(fmt::format("dataset '{}' ({}) is a file: a copy with new colour images needs a folder dataset",
                              src.root(), src.format()));
  const fs::path root = fs::weakly_canonical(src.root());
  fs::path final_out = fs::weakly_canonical(fs::absolute(out_dir));
  if (final_out.filename().empty()) final_out = final_out.parent_path();  // "out/"
  if (final_out == root) throw IoError(fmt::format("output folder '{}' is the input dataset itself", out_dir));
  {
    auto rel = final_out.lexically_relative(root);
    if (!rel.empty() && *rel.begin() != "..")
      throw IoError(fmt::format("output folder '{}' is inside the input dataset '{}'", out_dir, src.root()));
  }
  if (fs::exists(final_out) && !fs::is_directory(final_out))
    throw IoError(fmt::format("output folder '{}' exists and is not a folder", out_dir));
  staging_.emplace(final_out.string());
  copy_dataset_files(src, root, staging_->path());  // on a throw, ~StagingFolder removes the copy
}

DatasetMirror::~DatasetMirror() = default;

void DatasetMirror::commit() { staging_->commit(); }

void DatasetMirror::write_color(size_t i, const cv::Mat& bgr) const {
  if (bgr.empty() || bgr.type() != CV_8UC3)
    throw Error(fmt::format("DatasetMirror: frame {} image must be non-empty CV_8UC3", i));
  const fs::path target = fs::path(staging_->path()) / src_.color_relpath(i);
  const std::string ext = target.extension().string();
  write_atomic_with(target.string(), [&](const std::string& tmp) {
    // imwrite picks the codec from the extension, so encode then write.
    std::vector<uchar> buf;
    if (!cv::imencode(ext.empty() ? ".png" : ext, bgr, buf))
      throw IoError(fmt::format("cannot encode '{}'", target.string()));
    FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) throw IoError(fmt::format("cannot open '{}' for writing", tmp));
    const size_t n = std::fwrite(buf.data(), 1, buf.size(), f);
    std::fclose(f);
    if (n != buf.size()) throw IoError(fmt::format("cannot write '{}'", tmp));
  });
}

}  // namespace seamesh
