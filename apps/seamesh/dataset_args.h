#pragma once
// The dataset options every command that reads a dataset shares, declared
// once: --settings, --set, --format, --frames, --out (with --overwrite) and
// --enhance, with one meaning and one help text each.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "seamesh/core/settings.h"

namespace seamesh::cli {

// Which of the shared options a command takes (bit flags).
enum DatasetOption : unsigned {
  kOptSettings = 1u << 0,
  kOptSet = 1u << 1,
  kOptFormat = 1u << 2,
  kOptFrames = 1u << 3,
  kOptOut = 1u << 4,  // --out and --overwrite
  kOptEnhance = 1u << 5,
  kOptAll = (1u << 6) - 1,
};

struct DatasetArgs {
  std::string dataset;  // the positional argument (not added here)
  std::string settings, format, frames, out, enhance;
  std::vector<std::string> overrides;
  bool overwrite = false;
};

// Per-command wording: what --settings and --out hold, and whether --out is required.
struct DatasetOptionText {
  std::string settings =
      "Settings file (ORB-SLAM2 style + seamesh sections); default: DATASET/settings.yaml when present";
  std::string out = "Output folder";
  bool out_required = true;
};

// Adds the options `which` selects to `c`, bound to `a`.
void add_dataset_options(CLI::App* c, DatasetArgs& a, unsigned which, const DatasetOptionText& text = {});

// The settings the options give: --settings (default DATASET/settings.yaml
// when present), then each --set, --format (Dataset.format), --enhance
// (Enhance.method) and --frames (Pipeline.first_frame/last_frame), with
// every key checked as `run` checks them. Throws Error naming the option or
// key on a bad value.
Settings dataset_settings(const DatasetArgs& a);

// [first, last) of a dataset of `size` frames from Pipeline.first_frame /
// last_frame (last clamped to size). Throws Error naming the command and the
// dataset when the range holds no frame.
std::pair<size_t, size_t> frame_range(const Settings& s, size_t size, const std::string& command,
                                      const std::string& dataset);

// The output folder of a command, checked before anything is written.
// check_out_folder() has no side effect: it throws Error (exit 1) when `out`
// exists and is not a folder, or is a non-empty folder and `overwrite` is
// false (the message names the folder and --overwrite), or when clearing it
// would be unsafe (/, the home folder or one above it, the working folder or
// one above it, the dataset or a folder holding it). prepare_out_folder()
// then clears it (with `overwrite`) and creates it; call it once every
// argument and setting has been checked.
void check_out_folder(const std::string& out, bool overwrite, const std::string& dataset = "");
void prepare_out_folder(const std::string& out, bool overwrite, const std::string& dataset = "");

}  // namespace seamesh::cli
