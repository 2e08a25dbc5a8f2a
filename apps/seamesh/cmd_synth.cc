// `seamesh synth`: writes a synthetic underwater RGB-D sequence with exact
// ground truth in TUM layout (see synth/sequence.h).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <iostream>
#include <memory>

#include "command.h"
#include "dataset_args.h"
#include "interrupt.h"
#include "seamesh/core/error.h"
#include "seamesh/core/settings.h"
#include "seamesh/core/staging_folder.h"
#include "seamesh/pipeline/settings_reference.h"
#include "seamesh/synth/sequence.h"
#include "seamesh/synth/synth_options.h"
#ifdef SEAMESH_HAVE_MAPPING
#include "seamesh/mapping/mesh_writers.h"
#endif

namespace seamesh::cli {
namespace {

// synth --frames: "N", "0:N" or ":N" (the frames made). Throws Error otherwise.
int synth_frame_count(const std::string& v) {
  const auto colon = v.find(':');
  const std::string a = colon == std::string::npos ? "0" : v.substr(0, colon);
  const std::string b = colon == std::string::npos ? v : v.substr(colon + 1);
  try {
    size_t pa = 0, pb = 0;
    const int first = a.empty() ? 0 : std::stoi(a, &pa);
    const int n = std::stoi(b, &pb);
    if ((!a.empty() && pa != a.size()) || pb != b.size() || n <= 0) throw std::invalid_argument("bad");
    if (first != 0)
      throw Error(fmt::format("synth --frames '{}': synth makes a sequence from frame 0; give 0:N or --num-frames N, "
                              "then select frames with the other commands' --frames A:B", v));
    return n;
  } catch (const std::logic_error&) {
    throw Error(fmt::format("synth --frames '{}': expected 0:N or N, a positive number of frames", v));
  }
}

struct SynthArgs {
  DatasetArgs d;  // --settings, --set, --out, --overwrite (no input dataset)
  std::string water, path, seabed, frames, scene_mesh;
  int num_frames = -1, seed = -1, threads = -1, width = -1, height = -1, passes = -1;
  double speed = -1, altitude = -1, fps = -1, stereo = -1;
  bool clean = false;
};

const Registrar kRegistrar(40, [](CLI::App& app) {
  auto a = std::make_shared<SynthArgs>();
  CLI::App* c = app.add_subcommand(
      "synth", "Generate a synthetic underwater RGB-D sequence with exact ground truth (TUM layout)");
  DatasetOptionText out_text;
  out_text.settings = "Settings file with Synth.* keys (the options below override it)";
  out_text.out = "Output folder (created; a non-empty one needs --overwrite)";
  add_dataset_options(c, a->d, kOptSettings | kOptSet | kOptOut, out_text);
  CLI::Option* num = c->add_option("--num-frames", a->num_frames, "Number of frames to make (default 300)");
  c->add_option("--frames", a->frames,
                "The frames to make, 0:N (or N): synth makes a sequence, so its range must start at 0, where the "
                "other commands' --frames A:B selects from one")
      ->type_name("0:N")
      ->excludes(num);
  c->add_option("--water", a->water, "Water type: none, or Jerlov I IA IB II III 1 3 5 7 9 (default none)");
  c->add_option("--seed", a->seed, "Random seed of scene, motion and noise (default 1)");
  c->add_option("--path", a->path,
                "Camera path: loop, lawnmower, line, or survey (--passes lawnmowers over one area, back and forth) "
                "(default loop)");
  c->add_option("--passes", a->passes, "Passes of --path survey over its area (Synth.survey_passes, default 3)");
  c->add_option("--seabed", a->seabed,
                "Seabed: natural, or uniform (one texture tile repeated, no rocks or markers: repeated structure) "
                "(default natural)");
  c->add_option("--speed", a->speed, "Vehicle speed, m/s (default 0.5)");
  c->add_option("--altitude", a->altitude, "Altitude above the seabed, m (default 2.5)");
  c->add_option("--fps", a->fps, "Frame rate (default 30)");
  c->add_option("--width", a->width, "Image width (default 640)");
  c->add_option("--height", a->height, "Image height (default 480)");
  c->add_option("--threads", a->threads, "Render threads (default: all cores)");
  c->add_option("--stereo", a->stereo,
                "Also render a right camera BASELINE m to the right (a rectified pair): right/, exact disparity/, "
                "and settings.yaml for stereo depth")
      ->type_name("BASELINE");
  c->add_flag("--clean", a->clean, "With --water, also write the undegraded colour to rgb_clean/");
#ifdef SEAMESH_HAVE_MAPPING
  c->add_option("--scene-mesh", a->scene_mesh,
                "Also write the ground-truth scene (world frame of groundtruth.txt) as this textured OBJ, e.g. for "
                "`seamesh render` of what the camera saw");
#endif
  c->callback([a] {
    const StopOnSignal stop;  // Ctrl-C: stop after the frames being rendered, nothing written
    check_out_folder(a->d.out, a->d.overwrite);
    Settings s = a->d.settings.empty() ? Settings() : Settings::load(a->d.settings);
    for (const auto& kv : a->d.overrides) apply_set_override(s, kv);
    if (!a->frames.empty()) a->num_frames = synth_frame_count(a->frames);
    if (a->num_frames >= 0) s.set("Synth.frames", (double)a->num_frames);
    if (a->seed >= 0) s.set("Synth.seed", (double)a->seed);
    if (a->threads >= 0) s.set("Synth.threads", (double)a->threads);
    if (a->width >= 0) s.set("Synth.width", (double)a->width);
    if (a->height >= 0) s.set("Synth.height", (double)a->height);
    if (a->speed >= 0) s.set("Synth.speed_mps", a->speed);
    if (a->altitude >= 0) s.set("Synth.altitude_m", a->altitude);
    if (a->fps >= 0) s.set("Synth.fps", a->fps);
    if (a->stereo >= 0) s.set("Synth.stereo_baseline_m", a->stereo);
    if (!a->water.empty()) s.set("Synth.water", a->water);
    if (!a->path.empty()) s.set("Synth.path", a->path);
    if (a->passes >= 0) s.set("Synth.survey_passes", (double)a->passes);
    if (!a->seabed.empty()) s.set("Synth.seabed", a->seabed);
    check_all_settings(Settings(s));
    const SynthOptions o = read_synth_options(s);
    report_unused_keys(s, "synth");
    spdlog::info("synth: {} frames {}x{} at {} fps, path {}, seabed {}, water {}, seed {}{} -> {}", o.frames, o.width,
                 o.height, o.fps, o.path, o.seabed, o.water, o.seed,
                 o.stereo_baseline_m > 0 ? fmt::format(", stereo baseline {} m", o.stereo_baseline_m) : "", a->d.out);
    // Written in full beside --out, which takes the dataset only once it is
    // whole: a failure or Ctrl-C leaves --out as it was.
    SynthSummary sum;
    {
      StagingFolder staging(a->d.out);
      sum = generate_sequence(o, staging.path(), a->clean, stop_flag());
      prepare_out_folder(a->d.out, a->d.overwrite);
      staging.commit();
    }
    sum.out_dir = a->d.out;
#ifdef SEAMESH_HAVE_MAPPING
    if (!a->scene_mesh.empty()) {
      // The scene is rebuilt from the same options (deterministic in the seed).
      const SynthSequence seq(o);
      write_obj(a->scene_mesh, seq.scene().mesh);
      std::cout << fmt::format("synth: scene mesh {} ({} faces)\n", a->scene_mesh, seq.scene().mesh.faces.size());
    }
#endif
    std::cout << fmt::format(
        "synth: wrote {} frames to {} in {:.1f} s ({:.1f} ms/frame); scene {} faces, {} markers, path {:.1f} m\n",
        sum.frames, sum.out_dir, sum.seconds, 1000.0 * sum.seconds / std::max<size_t>(1, sum.frames), sum.scene_faces,
        sum.markers, sum.path_length_m);
    std::cout << fmt::format("synth: run it with: seamesh run {0} --settings {0}/settings.yaml --out OUT\n", sum.out_dir);
  });
});

}  // namespace
}  // namespace seamesh::cli
