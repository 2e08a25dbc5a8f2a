#pragma once
// Shared by `seamesh run`, `seamesh demo` and the commands that read a dataset.
#include <string>

#include "seamesh/core/settings.h"
#include "seamesh/pipeline/pipeline.h"

namespace seamesh::cli {

// The settings file given, else DATASET/settings.yaml, else empty settings
// (the camera then comes from the dataset format, e.g. ICL-NUIM).
Settings load_run_settings(const std::string& settings_path, const std::string& dataset);
// "A:B", "A:", ":B". Throws Error on anything else.
void apply_frame_range(Settings& s, const std::string& range);
// Opens the dataset, picks the camera (Camera.* keys, else the format's
// published camera), checks every setting, then prepares out_dir
// (dataset_args.h: refused when not empty, cleared with `overwrite`),
// installs SIGINT/SIGTERM handlers that stop the run cleanly, and runs the
// pipeline into out_dir.
RunSummary run_dataset(const std::string& dataset, const Settings& s, const std::string& out_dir,
                       const std::vector<AteRow>& compare_ate = {}, bool overwrite = false);

}  // namespace seamesh::cli
