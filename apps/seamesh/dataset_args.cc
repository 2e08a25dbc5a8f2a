#include "dataset_args.h"

#include <fmt/format.h>

#include <cstdlib>
#include <filesystem>

#include "run_common.h"
#include "seamesh/core/atomic_file.h"
#include "seamesh/core/error.h"
#include "seamesh/pipeline/pipeline_options.h"
#include "seamesh/pipeline/settings_reference.h"

namespace fs = std::filesystem;

namespace seamesh::cli {
namespace {

// `a` is `b` or a folder above it (both canonical).
bool same_or_above(const fs::path& a, const fs::path& b) {
  const fs::path rel = b.lexically_relative(a);
  return !rel.empty() && *rel.begin() != "..";
}

fs::path canonical_or_empty(const std::string& p) {
  std::error_code ec;
  if (p.empty()) return {};
  fs::path c = fs::weakly_canonical(fs::absolute(p), ec);
  if (ec) return {};
  if (c.filename().empty()) c = c.parent_path();  // "out/"
  return c;
}

}  // namespace

void add_dataset_options(CLI::App* c, DatasetArgs& a, unsigned which, const DatasetOptionText& text) {
  if (which & kOptSettings)
    c->add_option("--settings", a.settings, text.settings);
  if (which & kOptSet)
    c->add_option("--set", a.overrides, "Override a setting: KEY=VALUE (repeatable; an unknown key is an error)");
  if (which & kOptFormat)
    c->add_option("--format", a.format,
                  "Dataset layout: auto, tum, icl, flsea, folder, euroc, stereo, bag (overrides Dataset.format)");
  if (which & kOptFrames)
    c->add_option("--frames", a.frames, "Frame range A:B of the dataset (B exclusive; either may be empty)")
        ->type_name("A:B");
  if (which & kOptOut) {
    CLI::Option* o = c->add_option("--out", a.out, text.out);
    if (text.out_required) o->required();
    c->add_flag("--overwrite", a.overwrite, "Clear a non-empty --out first (without it, one is refused)");
  }
  if (which & kOptEnhance)
    c->add_option("--enhance", a.enhance,
                  "Enhancement: physical (needs depth), classic, none or onnx:FILE (overrides Enhance.method)");
}

Settings dataset_settings(const DatasetArgs& a) {
  Settings s = load_run_settings(a.settings, a.dataset);
  for (const auto& kv : a.overrides) apply_set_override(s, kv);
  if (!a.format.empty()) s.set("Dataset.format", a.format);
  if (!a.enhance.empty()) s.set("Enhance.method", a.enhance);
  if (!a.frames.empty()) apply_frame_range(s, a.frames);
  // Every key, as `run` reads them (on a copy: the original still tells which
  // keys the command used), so that a bad value fails before anything is written.
  check_all_settings(Settings(s));
  return s;
}

std::pair<size_t, size_t> frame_range(const Settings& s, size_t size, const std::string& command,
                                      const std::string& dataset) {
  const PipelineOptions po = read_pipeline_options(s);
  const size_t first = std::min<size_t>(static_cast<size_t>(po.first_frame), size);
  const size_t last = po.last_frame < 0 ? size : std::min<size_t>(static_cast<size_t>(po.last_frame), size);
  if (last <= first)
    throw Error(fmt::format("{}: no frames in [{}, {}) of '{}' ({} frames)", command, po.first_frame,
                            po.last_frame < 0 ? std::string("end") : std::to_string(po.last_frame), dataset, size));
  return {first, last};
}

void check_out_folder(const std::string& out, bool overwrite, const std::string& dataset) {
  if (out.empty()) return;
  std::error_code ec;
  if (!fs::exists(out, ec)) return;
  if (!fs::is_directory(out, ec)) throw Error(fmt::format("--out '{}' exists and is not a folder", out));
  if (fs::is_empty(out, ec)) return;
  if (!overwrite)
    throw Error(fmt::format("--out '{}' is not empty: pass --overwrite to clear it first, or choose a new folder", out));
  const fs::path target = canonical_or_empty(out);
  auto refuse = [&](const std::string& why) {
    throw Error(fmt::format("--overwrite: refusing to clear --out '{}': {}", out, why));
  };
  if (target.empty() || target == target.root_path()) refuse("it is the root folder");
  if (const char* home = std::getenv("HOME"); home && *home && same_or_above(target, canonical_or_empty(home)))
    refuse("it is the home folder or holds it");
  if (same_or_above(target, canonical_or_empty(fs::current_path(ec).string())))
    refuse("it is the working folder or holds it");
  if (!dataset.empty()) {
    const fs::path ds = canonical_or_empty(dataset);
    if (!ds.empty() && (same_or_above(target, ds) || same_or_above(ds, target)))
      refuse(fmt::format("it is, holds or is inside the dataset '{}'", dataset));
  }
}

void prepare_out_folder(const std::string& out, bool overwrite, const std::string& dataset) {
  if (out.empty()) return;
  check_out_folder(out, overwrite, dataset);
  std::error_code ec;
  if (overwrite && fs::is_directory(out, ec)) {
    // The folder's entries, not the folder (it may be a mount point or a link);
    // remove_all does not follow links inside it.
    for (const auto& e : fs::directory_iterator(out)) {
      fs::remove_all(e.path(), ec);
      if (ec) throw IoError(fmt::format("--overwrite: cannot remove '{}': {}", e.path().string(), ec.message()));
    }
  }
  ensure_directory(out);
}

}  // namespace seamesh::cli
