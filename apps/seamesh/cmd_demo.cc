// `seamesh demo`: the whole system on a synthetic underwater dive, with and
// without enhancement. Needs nothing but the repository.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <iostream>

#include "command.h"
#include "dataset_args.h"
#include "run_common.h"
#include "seamesh/core/atomic_file.h"
#include "seamesh/core/error.h"
#include "seamesh/core/provenance.h"
#include "seamesh/core/timer.h"
#include "seamesh/synth/synthesizer.h"

namespace fs = std::filesystem;

namespace seamesh::cli {
namespace {

constexpr const char* kDemoMarker = ".seamesh-demo";

struct DemoArgs {
  std::string out = "seamesh_demo";
  std::string frames = "0:300";
  bool overwrite = false;
  std::string water = "9";
  uint64_t seed = 1;
  std::string enhance = "physical";
};

const Registrar kRegistrar(10, [](CLI::App& app) {
  auto a = std::make_shared<DemoArgs>();
  CLI::App* demo = app.add_subcommand(
      "demo", "Generate a synthetic underwater dive and map it with and without enhancement (no download needed)");
  demo->add_option("--out", a->out, "Output folder (a previous demo's is replaced)")->capture_default_str();
  demo->add_flag("--overwrite", a->overwrite,
                 "Clear a non-empty --out first (without it, one is refused unless it holds a previous demo)");
  demo->add_option("--frames", a->frames,
                   "Frame range A:B mapped (B exclusive); the synthetic dive has B frames (30 to 100000); a "
                   "single number N is 0:N")
      ->type_name("A:B")
      ->capture_default_str();
  demo->add_option("--water", a->water, "Jerlov water type of the degradation (I IA IB II III 1 3 5 7 9)")->capture_default_str();
  demo->add_option("--seed", a->seed, "Random seed of the scene, path and noise")->capture_default_str();
  demo->add_option("--enhance", a->enhance, "Enhancement compared against none")->capture_default_str();
  demo->callback([a] {
    Stopwatch total;
    const fs::path out(a->out);
    const std::string data_dir = (out / fmt::format("dive_water{}", a->water)).string();
    // The README's first command ends with `seamesh demo`: running it again
    // replaces the previous demo (marked by kDemoMarker), and nothing else.
    const bool previous_demo = fs::exists(out / kDemoMarker);
    const bool overwrite = a->overwrite || previous_demo;
    check_out_folder(a->out, overwrite);
    // --frames: the range mapped, its end the length of the dive.
    const std::string range = a->frames.find(':') == std::string::npos ? "0:" + a->frames : a->frames;
    Settings frames_only;
    apply_frame_range(frames_only, range);
    if (!frames_only.has("Pipeline.last_frame"))
      throw Error(fmt::format("demo --frames '{}': give the end B (the dive's length)", a->frames));
    const int dive_frames = std::stoi(frames_only.get_string("Pipeline.last_frame"));
    if (dive_frames < 30 || dive_frames > 100000)
      throw Error(fmt::format("demo --frames '{}': the dive needs 30 to 100000 frames, not {}", a->frames, dive_frames));
    const std::string first_frame = frames_only.has("Pipeline.first_frame") ? frames_only.get_string("Pipeline.first_frame") : "0";
    if (std::stoi(first_frame) >= dive_frames)
      throw Error(fmt::format("demo --frames '{}': the range holds no frame", a->frames));

    SynthOptions so;
    so.frames = dive_frames;
    so.seed = a->seed;
    so.water = a->water;
    so.check();
    if (previous_demo && !a->overwrite) spdlog::info("demo: replacing the previous demo in {}", a->out);
    prepare_out_folder(a->out, overwrite);
    write_file_atomic((out / kDemoMarker).string(), generator_name() + "\n");
    std::cout << fmt::format("seamesh demo: 1/3 generating a {}-frame synthetic dive in Jerlov water type {} -> {}\n",
                             so.frames, so.water, data_dir);
    Stopwatch sw;
    generate_sequence(so, data_dir);
    const double synth_s = sw.elapsed_ms() / 1000.0;

    std::cout << "seamesh demo: 2/3 mapping without enhancement\n";
    Settings s_raw = load_run_settings("", data_dir);
    s_raw.set("Enhance.method", "none");
    s_raw.set("Pipeline.first_frame", first_frame);
    const RunSummary raw = run_dataset(data_dir, s_raw, (out / "none").string());

    std::cout << fmt::format("seamesh demo: 3/3 mapping with '{}' enhancement\n", a->enhance);
    Settings s_enh = load_run_settings("", data_dir);
    s_enh.set("Enhance.method", a->enhance);
    s_enh.set("Pipeline.first_frame", first_frame);
    std::vector<AteRow> compare;
    if (auto row = ate_row(raw)) compare.push_back(*row);
    const RunSummary enh = run_dataset(data_dir, s_enh, (out / a->enhance).string(), compare);

    std::cout << "\n=== seamesh demo ===\n";
    std::cout << fmt::format("synthetic dive: {} frames, water type {}, generated in {:.1f} s\n", so.frames, so.water, synth_s);
    std::cout << fmt::format("{:<22}{:>14}{:>14}\n", "", "none", a->enhance);
    auto ate = [](const RunSummary& r) { return r.ate ? fmt::format("{:.4f} m", r.ate->stats.rmse) : std::string("n/a"); };
    std::cout << fmt::format("{:<22}{:>14}{:>14}\n", "ATE RMSE (SE3)", ate(raw), ate(enh));
    std::cout << fmt::format("{:<22}{:>14}{:>14}\n", "frames tracked", fmt::format("{}/{}", raw.tracked, raw.frames),
                             fmt::format("{}/{}", enh.tracked, enh.frames));
    std::cout << fmt::format("{:<22}{:>14.0f}{:>14.0f}\n", "map inliers (median)", raw.median_inliers, enh.median_inliers);
    std::cout << fmt::format("{:<22}{:>14.2f}{:>14.2f}\n", "enhance ms (median)", raw.median_enhance_ms, enh.median_enhance_ms);
    std::cout << fmt::format("{:<22}{:>14.2f}{:>14.2f}\n", "track ms (median)", raw.median_track_ms, enh.median_track_ms);
    std::cout << fmt::format("{:<22}{:>14.2f}{:>14.2f}\n", "map ms (median)", raw.median_map_ms, enh.median_map_ms);
    std::cout << fmt::format("{:<22}{:>14}{:>14}\n", "mesh vertices", raw.vertices, enh.vertices);
    std::cout << fmt::format("{:<22}{:>14}{:>14}\n", "mesh triangles", raw.triangles, enh.triangles);
    std::cout << fmt::format("total {:.1f} s\n\n", total.elapsed_ms() / 1000.0);
    const std::string best = (out / a->enhance).string();
    std::cout << fmt::format("open {}/report.html in a browser, {}/mesh.obj in MeshLab or Blender,\n", best, best);
    std::cout << fmt::format("or run: seamesh view {}\n", best);
  });
});

}  // namespace
}  // namespace seamesh::cli
