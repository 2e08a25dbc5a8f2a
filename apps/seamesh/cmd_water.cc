// `seamesh degrade`, `seamesh enhance` and `seamesh eval image`: the water stage.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <sstream>

#include "command.h"
#include "dataset_args.h"
#include "interrupt.h"
#include "seamesh/core/atomic_file.h"
#include "seamesh/core/error.h"
#include "seamesh/core/settings.h"
#include "seamesh/core/staging_folder.h"
#include "seamesh/core/stats.h"
#include "seamesh/core/timer.h"
#include "seamesh/eval/image_metrics.h"
#include "seamesh/io/dataset.h"
#include "seamesh/pipeline/progress.h"
#include "seamesh/pipeline/provenance_json.h"
#include "seamesh/water/degrade.h"
#include "seamesh/water/enhancer.h"
#include "seamesh/water/feature_metrics.h"
#include "seamesh/water/water_model.h"

namespace seamesh::cli {
namespace {

namespace fs = std::filesystem;

bool is_image_file(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), ::tolower);
  return e == ".png" || e == ".jpg" || e == ".jpeg" || e == ".tif" || e == ".tiff" || e == ".bmp";
}

// The dataset at `path`, or nullopt when it is plain images (a file, or a
// folder without a dataset layout).
std::unique_ptr<Dataset> try_open_dataset(const std::string& path, const DatasetOptions& o) {
  if (!fs::is_directory(path)) return nullptr;
  try {
    detect_dataset_format(path);
  } catch (const Error&) {
    return nullptr;
  }
  return open_dataset(path, o);
}

// Plain images: the file itself, or the images directly inside the folder, sorted.
std::vector<fs::path> plain_images(const std::string& path) {
  std::vector<fs::path> v;
  if (fs::is_regular_file(path)) {
    if (!is_image_file(path)) throw IoError(fmt::format("'{}' is not an image (png, jpg, tif, bmp)", path));
    v.emplace_back(path);
    return v;
  }
  if (!fs::is_directory(path)) throw IoError(fmt::format("'{}' does not exist", path));
  for (const auto& e : fs::directory_iterator(path))
    if (e.is_regular_file() && is_image_file(e.path())) v.push_back(e.path());
  std::sort(v.begin(), v.end());
  if (v.empty())
    throw IoError(fmt::format("'{}' is neither a dataset (tum, icl, flsea, folder) nor a folder of images", path));
  return v;
}

cv::Mat read_image(const fs::path& p) {
  cv::Mat m = cv::imread(p.string(), cv::IMREAD_COLOR);
  if (m.empty()) throw IoError(fmt::format("cannot read image '{}'", p.string()));
  return m;
}

void write_image(const fs::path& p, const cv::Mat& bgr) {
  std::vector<uchar> buf;
  std::string ext = p.extension().string();
  if (!cv::imencode(ext.empty() ? ".png" : ext, bgr, buf)) throw IoError(fmt::format("cannot encode '{}'", p.string()));
  write_file_atomic(p.string(), std::string(buf.begin(), buf.end()));
}

uint64_t frame_seed(uint64_t seed, size_t i) { return seed * 0x9E3779B97F4A7C15ull + i; }

// Writes frames [first, last) of `ds` into `mirror` with write_frame(i) and
// copies the colour images of the others as they are, then clears --out
// (with --overwrite) and puts the copy under its final name. A frame that
// fails stops there: the temporary copy is removed and --out is left as it
// was.
void mirror_frames(const char* command, const Dataset& ds, DatasetMirror& mirror, const DatasetArgs& args,
                   size_t first, size_t last, const std::function<void(size_t)>& write_frame,
                   const std::function<void()>& finish) {
  size_t i = 0;
  Progress progress(command, last - first);
  try {
    for (; i < ds.size(); ++i) {
      throw_if_stopped(command);
      if (i >= first && i < last) {
        write_frame(i);
        progress.update(i - first + 1);
        continue;
      }
      const fs::path to = fs::path(mirror.work_dir()) / ds.color_relpath(i);
      fs::create_directories(to.parent_path());
      fs::copy_file(fs::path(ds.root()) / ds.color_relpath(i), to, fs::copy_options::overwrite_existing);
    }
    progress.finish();
    finish();
    prepare_out_folder(args.out, args.overwrite, args.dataset);
  } catch (const fs::filesystem_error& e) {
    spdlog::error("{}: stopped at frame {} of {}; nothing was written to '{}'", command, i, ds.size(), mirror.out_dir());
    throw IoError(fmt::format("{}: cannot copy frame {}'s colour image: {}", command, i, e.what()));
  } catch (...) {
    spdlog::error("{}: stopped at frame {} of {}; nothing was written to '{}'", command, i, ds.size(), mirror.out_dir());
    throw;
  }
  mirror.commit();
}

// ---------------------------------------------------------------- degrade
struct DegradeArgs {
  DatasetArgs d;  // DATASET and the shared dataset options
  std::string water;
  std::string model = "jaffe";
  uint64_t seed = 1;
  double range_scale = 1.0;
  std::optional<double> global_light;
  std::optional<double> psf_angle, ambient_depth;
  std::vector<double> veil;
  bool light = false, no_noise = false;
};

void run_degrade(const DegradeArgs& a) {
  const StopOnSignal stop;  // Ctrl-C: stop at the next frame, nothing written
  check_out_folder(a.d.out, a.d.overwrite, a.d.dataset);
  const Settings s = dataset_settings(a.d);
  WaterParams p = water_preset(a.water);
  p.model = water_model_from_name(a.model);
  if (a.global_light) {
    if (p.model != WaterModel::kUwcnn)
      throw Error(fmt::format("degrade: --global-light applies to --model uwcnn only, not '{}'", a.model));
    p.global_light = *a.global_light;
  }
  if ((a.psf_angle || a.ambient_depth || !a.veil.empty()) && p.model != WaterModel::kPsf)
    throw Error(fmt::format("degrade: --psf-angle, --ambient-depth and --veil apply to --model psf only, not '{}'",
                            a.model));
  if (a.psf_angle) p.psf_angle_rad = *a.psf_angle;
  if (a.ambient_depth) p.ambient_depth_m = *a.ambient_depth;
  if (!a.veil.empty()) {
    if (a.veil.size() != 3) throw Error(fmt::format("degrade: --veil wants three values R,G,B, got {}", a.veil.size()));
    for (int c = 0; c < 3; ++c) p.veil[c] = a.veil[c];
  }
  p.range_scale = a.range_scale;
  p.light.enabled = a.light;
  if (a.no_noise) p.shot_dn2_per_dn = p.read_sigma_dn = 0;
  p.check();
  auto ds = open_dataset(a.d.dataset, read_dataset_options(s));
  if (ds->size() == 0) throw IoError(fmt::format("dataset '{}' has no frames", a.d.dataset));
  const auto [first, last] = frame_range(s, ds->size(), "degrade", a.d.dataset);
  // The copy would pair degraded left images with clean right ones.
  if (ds->has_right())
    throw Error(fmt::format("degrade: dataset '{}' is a stereo pair and degrade writes the colour (left) images only; "
                            "make degraded stereo dives with `seamesh synth --stereo B --water T`",
                            a.d.dataset));
  DatasetMirror mirror(*ds, a.d.out);
  spdlog::info("degrade: frames [{}, {}) of {} ({}) with model {}, Jerlov type {}, range scale {}, seed {} -> {}",
               first, last, ds->root(), ds->format(), water_model_name(p.model), a.water, p.range_scale, a.seed,
               a.d.out);
  Stopwatch sw;
  mirror_frames(
      "degrade", *ds, mirror, a.d, first, last,
      [&](size_t i) {
        RgbdFrame f = ds->load(i);
        if (f.depth_m.empty()) throw IoError(fmt::format("{} has no depth; degradation needs RGB-D", f.name()));
        mirror.write_color(i, degrade_image(f.color, f.depth_m, p, frame_seed(a.seed, i)));
      },
      [&] {
        write_water_yaml((fs::path(mirror.work_dir()) / "water.yaml").string(), p,
                         {fmt::format("seed: {}", a.seed), "frame_seed: \"seed * 0x9E3779B97F4A7C15 + frame index\"",
                          fmt::format("jerlov_type: \"{}\"", a.water), fmt::format("source: \"{}\"", ds->root()),
                          fmt::format("frames: {}", ds->size()), fmt::format("degraded_frames: \"{}:{}\"", first, last)});
      });
  spdlog::info("degrade: wrote {} frames ({} degraded) and water.yaml in {:.1f} s", ds->size(), last - first,
               sw.elapsed_ms() / 1000.0);
}

// ---------------------------------------------------------------- enhance
struct EnhanceArgs {
  DatasetArgs d;  // INPUT and the shared dataset options
  std::string method_old;
};

void run_enhance(EnhanceArgs& a) {
  const StopOnSignal stop;  // Ctrl-C: stop at the next frame, nothing written
  if (!a.method_old.empty()) {
    spdlog::warn("enhance: --method is deprecated: use --enhance {} (as in run)", a.method_old);
    if (a.d.enhance.empty()) a.d.enhance = a.method_old;
  }
  check_out_folder(a.d.out, a.d.overwrite, a.d.dataset);
  Settings s = dataset_settings(a.d);
  const EnhanceOptions o = read_enhance_options(s);
  auto enh = make_enhancer(o);
  const std::string& input = a.d.dataset;
  const std::string& out = a.d.out;
  auto ds = try_open_dataset(input, read_dataset_options(s));
  std::vector<double> ms;
  if (ds) {
    if (ds->has_right())
      spdlog::warn("enhance: dataset '{}' is a stereo pair; only the colour (left) images are enhanced, the right "
                   "ones are copied as they are",
                   ds->root());
    const auto [first, last] = frame_range(s, ds->size(), "enhance", input);
    DatasetMirror mirror(*ds, out);
    spdlog::info("enhance: frames [{}, {}) of {} ({}) with '{}' -> {}", first, last, ds->root(), ds->format(),
                 enh->name(), out);
    mirror_frames(
        "enhance", *ds, mirror, a.d, first, last,
        [&](size_t i) {
          RgbdFrame f = ds->load(i);
          if (enh->needs_depth() && f.depth_m.empty())
            throw Error(fmt::format("enhance: method '{}' needs depth and {} has none", o.method, f.name()));
          Stopwatch sw;
          cv::Mat e = enh->enhance(f.color, enh->needs_depth() ? f.depth_m : cv::Mat());
          ms.push_back(sw.elapsed_ms());
          mirror.write_color(i, e);
        },
        [&] { s.write_effective((fs::path(mirror.work_dir()) / "enhance_settings.yaml").string()); });
  } else {
    auto files = plain_images(input);
    if (enh->needs_depth())
      throw Error(fmt::format(
          "enhance: method '{}' needs depth, but '{}' is plain images without depth; give an RGB-D dataset, or use "
          "--enhance classic, onnx:<file> or none",
          o.method, input));
    const auto [first, last] = frame_range(s, files.size(), "enhance", input);
    files = std::vector<fs::path>(files.begin() + first, files.begin() + last);
    for (const auto& f : files)
      if (fs::weakly_canonical(fs::path(out) / f.filename()) == fs::weakly_canonical(f))
        throw IoError(fmt::format("enhance: --out '{}' would overwrite the input '{}'", out, f.string()));
    spdlog::info("enhance: {} images from {} with '{}' -> {}", files.size(), input, enh->name(), out);
    // Written in full beside --out, which takes them only once every image
    // is done: an image that fails leaves --out as it was.
    StagingFolder staging(out);
    Progress progress("enhance", files.size(), "images");
    for (const auto& f : files) {
      throw_if_stopped("enhance");
      cv::Mat img = read_image(f);
      enh->request_estimate();  // unrelated images: no temporal smoothing across them
      Stopwatch sw;
      cv::Mat e = enh->enhance(img, cv::Mat());
      ms.push_back(sw.elapsed_ms());
      write_image(fs::path(staging.path()) / f.filename(), e);
      progress.update(ms.size());
    }
    progress.finish();
    s.write_effective((fs::path(staging.path()) / "enhance_settings.yaml").string());
    prepare_out_folder(out, a.d.overwrite, fs::is_directory(input) ? input : "");
    staging.commit();
  }
  spdlog::info("enhance: {} images, median {:.2f} ms per image", ms.size(), median(ms));
}

// ---------------------------------------------------------------- eval image
struct EvalImageArgs {
  DatasetArgs d;  // INPUT and the shared dataset options
  std::string reference, csv, json;
};

struct Row {
  std::string file;
  std::optional<double> psnr, ssim, uiqm, uciqe, gftt, orb, orb_inliers;
};

std::string cell(const std::optional<double>& v, int prec) {
  if (!v) return "";
  if (std::isinf(*v)) return "inf";
  return fmt::format("{:.{}f}", *v, prec);
}

void run_eval_image(const EvalImageArgs& a) {
  if (a.csv.empty() && a.d.out.empty()) throw Error("eval image: give --csv FILE or --out DIR (or both)");
  check_out_folder(a.d.out, a.d.overwrite, a.d.dataset);
  const Settings s = dataset_settings(a.d);
  const std::string& input = a.d.dataset;
  auto ds = try_open_dataset(input, read_dataset_options(s));
  // Names (relative, used to find the reference) and a loader per image, over --frames.
  std::vector<std::string> names;
  std::vector<fs::path> files;
  size_t first = 0;
  if (ds) {
    const auto range = frame_range(s, ds->size(), "eval image", input);
    first = range.first;
    for (size_t i = range.first; i < range.second; ++i) names.push_back(ds->color_relpath(i));
  } else {
    files = plain_images(input);
    const auto [b, e] = frame_range(s, files.size(), "eval image", input);
    files = std::vector<fs::path>(files.begin() + b, files.begin() + e);
    for (const auto& f : files) names.push_back(f.filename().string());
  }
  auto load = [&](size_t i) { return ds ? ds->load(first + i).color : read_image(files[i]); };
  // Reference image of `names[i]`: REF/<relpath>, or REF/<file name> for a flat folder.
  auto reference = [&](size_t i) -> cv::Mat {
    if (a.reference.empty()) return {};
    for (const fs::path& p : {fs::path(a.reference) / names[i], fs::path(a.reference) / fs::path(names[i]).filename()})
      if (fs::is_regular_file(p)) return read_image(p);
    return {};
  };
  if (!a.reference.empty() && !fs::is_directory(a.reference))
    throw IoError(fmt::format("reference folder '{}' does not exist", a.reference));

  std::vector<Row> rows(names.size());
  cv::Mat cur = names.empty() ? cv::Mat() : load(0);
  size_t missing_ref = 0;
  Progress progress("eval image", names.size(), "images");
  for (size_t i = 0; i < names.size(); ++i) {
    Row& r = rows[i];
    r.file = names[i];
    cv::Mat next = i + 1 < names.size() ? load(i + 1) : cv::Mat();
    cv::Mat ref = reference(i);
    if (!ref.empty()) {
      if (ref.size() != cur.size())
        throw IoError(fmt::format("reference of '{}' is {}x{}, the image {}x{}", names[i], ref.cols, ref.rows, cur.cols,
                                  cur.rows));
      r.psnr = psnr(cur, ref);
      r.ssim = ssim(cur, ref);
    } else if (!a.reference.empty()) {
      ++missing_ref;
    }
    r.uiqm = uiqm(cur);
    r.uciqe = uciqe(cur);
    r.gftt = gftt_count(cur);
    r.orb = orb_count(cur);
    if (!next.empty() && next.size() == cur.size()) r.orb_inliers = orb_inlier_matches(cur, next);
    cur = next;
    progress.update(i + 1);
  }
  progress.finish();
  if (missing_ref) spdlog::warn("eval image: {} of {} images have no reference in {}", missing_ref, names.size(), a.reference);

  // Summary: the mean of each column over the rows where it applies (finite values).
  Row mean;
  mean.file = "mean";
  auto avg = [&](std::optional<double> Row::*m) -> std::optional<double> {
    double sum = 0;
    size_t n = 0;
    for (const auto& r : rows)
      if ((r.*m) && std::isfinite(*(r.*m))) {
        sum += *(r.*m);
        ++n;
      }
    if (n == 0) return std::nullopt;
    return sum / n;
  };
  mean.psnr = avg(&Row::psnr);
  mean.ssim = avg(&Row::ssim);
  mean.uiqm = avg(&Row::uiqm);
  mean.uciqe = avg(&Row::uciqe);
  mean.gftt = avg(&Row::gftt);
  mean.orb = avg(&Row::orb);
  mean.orb_inliers = avg(&Row::orb_inliers);

  std::ostringstream csv;
  csv << "file,psnr,ssim,uiqm,uciqe,gftt,orb,orb_inliers\n";
  auto line = [&](const Row& r, int cp) {
    std::string f = r.file;
    if (f.find_first_of(",\"") != std::string::npos) {
      std::string q = "\"";
      for (char c : f) q += c == '"' ? std::string("\"\"") : std::string(1, c);
      f = q + "\"";
    }
    csv << f << "," << cell(r.psnr, 4) << "," << cell(r.ssim, 5) << "," << cell(r.uiqm, 4) << "," << cell(r.uciqe, 5)
        << "," << cell(r.gftt, cp) << "," << cell(r.orb, cp) << "," << cell(r.orb_inliers, cp) << "\n";
  };
  for (const auto& r : rows) line(r, 0);
  line(mean, 2);
  if (!a.csv.empty()) write_file_atomic(a.csv, csv.str());
  if (!a.d.out.empty()) {
    prepare_out_folder(a.d.out, a.d.overwrite, input);
    write_file_atomic((fs::path(a.d.out) / "image_metrics.csv").string(), csv.str());
    s.write_effective((fs::path(a.d.out) / "settings.yaml").string());
  }
  if (!a.json.empty() || !a.d.out.empty()) {
    auto jv = [](const std::optional<double>& v) -> nlohmann::json {
      if (!v || !std::isfinite(*v)) return nullptr;  // JSON has no infinity: identical images give null
      return *v;
    };
    auto jrow = [&](const Row& r) {
      return nlohmann::json{{"file", r.file},         {"psnr", jv(r.psnr)}, {"ssim", jv(r.ssim)},
                            {"uiqm", jv(r.uiqm)},     {"uciqe", jv(r.uciqe)}, {"gftt", jv(r.gftt)},
                            {"orb", jv(r.orb)},       {"orb_inliers", jv(r.orb_inliers)}};
    };
    nlohmann::json j;
    j["input"] = input;
    j["reference"] = a.reference;
    j["images"] = nlohmann::json::array();
    for (const auto& r : rows) j["images"].push_back(jrow(r));
    j["summary"] = jrow(mean);
    if (!a.json.empty()) write_file_atomic(a.json, j.dump(2) + "\n");
    if (!a.d.out.empty()) {
      j["command"] = "eval image";
      j["provenance"] = provenance_json(s.source());
      write_file_atomic((fs::path(a.d.out) / "summary.json").string(), j.dump(2) + "\n");
    }
  }
  std::cout << fmt::format("{} images: mean PSNR {} SSIM {} UIQM {} UCIQE {} GFTT {} ORB {} ORB inliers {}\n",
                           rows.size(), cell(mean.psnr, 2), cell(mean.ssim, 4), cell(mean.uiqm, 3),
                           cell(mean.uciqe, 4), cell(mean.gftt, 1), cell(mean.orb, 1), cell(mean.orb_inliers, 1));
}

const Registrar kRegistrar(30, [](CLI::App& app) {
  {
    auto a = std::make_shared<DegradeArgs>();
    std::string types;
    for (const auto& t : jerlov_types()) types += (types.empty() ? "" : " ") + t;
    std::string models;
    for (const auto& m : water_model_names()) models += (models.empty() ? "" : ", ") + m;
    CLI::App* c = app.add_subcommand(
        "degrade", "Make an RGB-D dataset underwater (Jerlov presets; jaffe, revised, uwcnn or psf image formation)");
    c->add_option("DATASET", a->d.dataset, "Input RGB-D dataset (tum, icl, flsea, folder)")->required();
    c->add_option("--water", a->water, "Jerlov water type: " + types)->required();
    c->add_option("--model", a->model,
                  "Image formation: " + models +
                      " (Jaffe-McGlamery; Akkaynak-Treibitz 2018 revised, spectral; UWCNN synthesis; blurred "
                      "direct signal with its own veil; docs/water_models.md)")
        ->capture_default_str();
    c->add_option("--global-light", a->global_light,
                  fmt::format("uwcnn only: the homogeneous global light A in [0,1] (default {})",
                              WaterParams().global_light));
    c->add_option("--psf-angle", a->psf_angle,
                  fmt::format("psf only: rms small-angle scattering angle in radians, in [0,0.1] (default {})",
                              WaterParams().psf_angle_rad));
    c->add_option("--ambient-depth", a->ambient_depth,
                  fmt::format("psf only: metres of water the ambient light crosses, which sets the veil's colour "
                              "(default {})",
                              WaterParams().ambient_depth_m));
    c->add_option("--veil", a->veil, "psf only: the veiling light R,G,B in [0,1] instead of the derived one")
        ->delimiter(',');
    DatasetOptionText out_text;
    out_text.out = "Output folder: the same layout with degraded colour images (those outside --frames copied as "
                   "they are) + water.yaml";
    add_dataset_options(c, a->d, kOptSettings | kOptSet | kOptFormat | kOptFrames | kOptOut, out_text);
    c->add_option("--seed", a->seed, "Noise seed")->capture_default_str();
    c->add_option("--range-scale", a->range_scale, "Multiply depth by this to get the simulated range")
        ->capture_default_str();
    c->add_flag("--light", a->light, "Add an artificial light 0.3 m above the camera");
    c->add_flag("--no-noise", a->no_noise, "No sensor noise");
    c->callback([a] { run_degrade(*a); });
  }
  {
    auto a = std::make_shared<EnhanceArgs>();
    CLI::App* c = app.add_subcommand("enhance", "Enhance underwater images (none, physical, classic, onnx:<file>)");
    c->add_option("INPUT", a->d.dataset, "RGB-D dataset, image file or folder of images")->required();
    DatasetOptionText out_text;
    out_text.out = "Output folder: a dataset's copy with enhanced colour images (those outside --frames copied as "
                   "they are), or the enhanced images; + enhance_settings.yaml";
    add_dataset_options(c, a->d, kOptAll, out_text);
    c->add_option("--method", a->method_old, "Deprecated: --enhance");
    c->callback([a] { run_enhance(*a); });
  }
  {
    auto a = std::make_shared<EvalImageArgs>();
    CLI::App* c = eval_subcommand(app)->add_subcommand("image", "Image metrics: PSNR, SSIM, UIQM, UCIQE, GFTT, ORB");
    c->add_option("INPUT", a->d.dataset, "Dataset or folder of images (or one image)")->required();
    c->add_option("--reference", a->reference, "Folder of reference images with the same relative names");
    c->add_option("--csv", a->csv, "Per-image CSV, then a summary row 'mean'");
    c->add_option("--json", a->json, "Also write the rows and summary as JSON");
    DatasetOptionText out_text;
    out_text.out = "Output folder: image_metrics.csv (as --csv), summary.json (as --json) and settings.yaml";
    out_text.out_required = false;
    add_dataset_options(c, a->d, kOptSettings | kOptSet | kOptFormat | kOptFrames | kOptOut, out_text);
    c->callback([a] { run_eval_image(*a); });
  }
});

}  // namespace
}  // namespace seamesh::cli
