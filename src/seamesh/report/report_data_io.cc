#include "seamesh/report/report_data_io.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "seamesh/core/error.h"
#include "seamesh/io/text_table.h"
#include "seamesh/io/trajectory_io.h"

namespace fs = std::filesystem;

namespace seamesh {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot read " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Column index by name from a header row; throws naming the file when a required one is missing.
std::map<std::string, size_t> header_columns(const std::vector<TextRow>& rows, const std::string& path) {
  if (rows.empty()) throw IoError(path + ": empty file, expected a header line");
  std::map<std::string, size_t> cols;
  for (size_t i = 0; i < rows[0].fields.size(); ++i) cols[rows[0].fields[i]] = i;
  return cols;
}

size_t require_column(const std::map<std::string, size_t>& cols, const std::string& name, const std::string& path) {
  const auto it = cols.find(name);
  if (it == cols.end()) throw IoError(path + ":1: missing column '" + name + "'");
  return it->second;
}

double field(const TextRow& row, size_t col, const std::string& path) {
  if (col >= row.fields.size())
    throw IoError(path + ":" + std::to_string(row.line_number) + ": expected at least " + std::to_string(col + 1) +
                  " columns, found " + std::to_string(row.fields.size()));
  return parse_double_field(row.fields[col], path, row.line_number);
}

std::optional<uint64_t> opt_count(const nlohmann::json& j, const char* key, const std::string& path) {
  if (!j.contains(key) || j[key].is_null()) return std::nullopt;
  if (!j[key].is_number() || j[key].get<double>() < 0)
    throw IoError(path + ": map_size." + key + " must be a non-negative number");
  return static_cast<uint64_t>(j[key].get<double>());
}

double opt_number(const nlohmann::json& j, const char* key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : std::numeric_limits<double>::quiet_NaN();
}

nlohmann::json parse_json_file(const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(slurp(path));
  } catch (const nlohmann::json::exception& e) {
    throw IoError(path + ": not valid JSON: " + e.what());
  }
  if (!j.is_object()) throw IoError(path + ": expected a JSON object");
  return j;
}

// summary.json's "loop_closing" object; `path` names the file in errors.
LoopClosingData parse_loop_closing(const nlohmann::json& j, const std::string& path) {
  if (!j.is_object()) throw IoError(path + ": loop_closing must be an object");
  LoopClosingData lc;
  auto integer = [&](const nlohmann::json& o, const char* key, const std::string& where, int fallback) {
    if (!o.contains(key) || o[key].is_null()) return fallback;
    if (!o[key].is_number()) throw IoError(path + ": " + where + "." + key + " must be a number");
    return static_cast<int>(o[key].get<double>());
  };
  lc.enabled = !j.contains("enabled") || !j["enabled"].is_boolean() || j["enabled"].get<bool>();
  lc.loops = integer(j, "loops", "loop_closing", 0);
  lc.merges = integer(j, "merges", "loop_closing", 0);
  if (!j.contains("closures") || j["closures"].is_null()) return lc;
  if (!j["closures"].is_array()) throw IoError(path + ": loop_closing.closures must be an array");
  for (size_t i = 0; i < j["closures"].size(); ++i) {
    const auto& c = j["closures"][i];
    const std::string where = "loop_closing.closures[" + std::to_string(i) + "]";
    if (!c.is_object()) throw IoError(path + ": " + where + " must be an object");
    LoopClosureRow r;
    r.kind = c.contains("kind") && c["kind"].is_string() ? c["kind"].get<std::string>() : "";
    if (r.kind != "loop" && r.kind != "merge")
      throw IoError(path + ": " + where + ".kind must be \"loop\" or \"merge\"");
    r.frame = integer(c, "frame", where, -1);
    r.keyframe = integer(c, "keyframe", where, -1);
    r.matched_keyframe = integer(c, "matched_keyframe", where, -1);
    r.matched_frame = integer(c, "matched_frame", where, -1);
    r.inliers = integer(c, "inliers", where, -1);
    r.stamp_s = opt_number(c, "stamp");
    r.correction_m = opt_number(c, "correction_m");
    r.correction_deg = opt_number(c, "correction_deg");
    r.time_ms = opt_number(c, "time_ms");
    r.global_ba_ms = opt_number(c, "global_ba_ms");
    using Target = std::pair<const char*, std::optional<Eigen::Vector3d>*>;
    for (const auto& [key, target] : {Target{"query_position", &r.query_position}, {"match_position", &r.match_position}}) {
      if (!c.contains(key) || c[key].is_null()) continue;
      const auto& p = c[key];
      if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() || !p[2].is_number())
        throw IoError(path + ": " + where + "." + key + " must be three numbers [x, y, z]");
      *target = Eigen::Vector3d(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
    }
    lc.closures.push_back(r);
  }
  return lc;
}

}  // namespace

std::optional<LoopClosingData> read_loop_closing(const std::string& dir) {
  std::error_code ec;
  const fs::path d(dir);
  std::optional<LoopClosingData> out;
  const std::string summary = (d / "summary.json").string();
  if (fs::is_regular_file(summary, ec)) {
    const nlohmann::json j = parse_json_file(summary);
    if (j.contains("loop_closing") && !j["loop_closing"].is_null()) out = parse_loop_closing(j["loop_closing"], summary);
  }
  const fs::path online = d / "trajectory_online.tum";
  if (fs::is_regular_file(online, ec)) {
    if (!out) out = LoopClosingData{true, 0, 0, {}, {}};
    out->online = read_tum(online.string());
  }
  return out;
}

std::vector<FrameTiming> read_timings_csv(const std::string& path) {
  const auto rows = read_text_rows(path);
  const auto cols = header_columns(rows, path);
  const size_t c_frame = require_column(cols, "frame", path), c_stamp = require_column(cols, "stamp", path),
               c_enh = require_column(cols, "enhance_ms", path), c_trk = require_column(cols, "track_ms", path),
               c_map = require_column(cols, "map_ms", path);
  // Frames dropped before tracking have a row with no times (drop column).
  const auto c_drop = cols.find("drop");
  const auto c_rss = cols.find("rss_mb");  // optional: runs before it had none
  std::vector<FrameTiming> out;
  for (size_t i = 1; i < rows.size(); ++i) {
    if (c_drop != cols.end() && c_drop->second < rows[i].fields.size()) {
      const std::string& d = rows[i].fields[c_drop->second];
      if (d == "forced" || d == "tracking_behind") continue;
    }
    FrameTiming t;
    t.frame = static_cast<int>(field(rows[i], c_frame, path));
    t.stamp_s = field(rows[i], c_stamp, path);
    t.enhance_ms = field(rows[i], c_enh, path);
    t.track_ms = field(rows[i], c_trk, path);
    t.map_ms = field(rows[i], c_map, path);
    if (c_rss != cols.end()) t.rss_mb = field(rows[i], c_rss->second, path);
    out.push_back(t);
  }
  return out;
}

FeatureCounts read_features_csv(const std::string& path) {
  const auto rows = read_text_rows(path);
  const auto cols = header_columns(rows, path);
  const size_t c_frame = require_column(cols, "frame", path);
  FeatureCounts f;
  std::vector<std::pair<size_t, std::vector<double>*>> series;
  for (const auto& [name, target] : std::vector<std::pair<std::string, std::vector<double>*>>{
           {"gftt_raw", &f.gftt_raw}, {"gftt_enhanced", &f.gftt_enhanced}, {"orb_raw", &f.orb_raw},
           {"orb_enhanced", &f.orb_enhanced}}) {
    const auto it = cols.find(name);
    if (it != cols.end()) series.emplace_back(it->second, target);
  }
  if (series.empty()) throw IoError(path + ":1: no feature column (gftt_raw, gftt_enhanced, orb_raw, orb_enhanced)");
  for (size_t i = 1; i < rows.size(); ++i) {
    f.frame.push_back(static_cast<int>(field(rows[i], c_frame, path)));
    for (auto& [col, target] : series) target->push_back(field(rows[i], col, path));
  }
  return f;
}

ReportData read_report_data(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw IoError("report: not a folder: " + dir);
  const fs::path d(dir);
  auto has = [&](const char* name) { return fs::is_regular_file(d / name, ec); };
  ReportData r;
  r.title = "seamesh report: " + d.filename().string();
  if (d.filename().empty()) r.title = "seamesh report: " + d.parent_path().filename().string();
  if (has("timings.csv")) r.timings = read_timings_csv((d / "timings.csv").string());
  if (has("trajectory.tum")) r.estimate = read_tum((d / "trajectory.tum").string());
  if (has("groundtruth_aligned.tum")) r.ground_truth = read_tum((d / "groundtruth_aligned.tum").string());
  if (has("features.csv")) r.features = read_features_csv((d / "features.csv").string());
  if (has("settings.yaml")) r.settings_text = slurp((d / "settings.yaml").string());
  if (has("summary.json")) {
    const std::string path = (d / "summary.json").string();
    const nlohmann::json j = parse_json_file(path);
    if (j.contains("dataset") && j["dataset"].is_string()) r.dataset = j["dataset"].get<std::string>();
    for (const auto& [key, value] : j.items()) {
      if (key == "dataset") continue;
      if (value.is_string()) r.summary.emplace_back(key, value.get<std::string>());
      else if (value.is_number_integer() || value.is_boolean()) r.summary.emplace_back(key, value.dump());
      else if (value.is_number()) {
        char buf[64];
        std::snprintf(buf, sizeof(buf), "%.6g", value.get<double>());
        r.summary.emplace_back(key, buf);
      }
    }
    if (j.contains("ate") && j["ate"].is_object()) {
      const auto& a = j["ate"];
      AteRow row;
      row.name = j.contains("enhance") && j["enhance"].is_string() ? "enhance: " + j["enhance"].get<std::string>()
                                                                   : "this run";
      row.rmse_m = opt_number(a, "rmse");
      row.mean_m = opt_number(a, "mean");
      row.median_m = opt_number(a, "median");
      row.std_m = opt_number(a, "std");
      row.min_m = opt_number(a, "min");
      row.max_m = opt_number(a, "max");
      const double matched = a.contains("matched") ? opt_number(a, "matched") : opt_number(a, "count");
      row.matched = std::isfinite(matched) && matched > 0 ? static_cast<size_t>(matched) : 0;
      r.ate.push_back(row);
    }
    if (j.contains("rpe") && j["rpe"].is_object()) {
      for (const auto& [key, name] : {std::pair{"delta_1_frame", "1 frame"}, std::pair{"delta_1_s", "1 s"}}) {
        if (!j["rpe"].contains(key) || !j["rpe"][key].is_object()) continue;
        const auto& e = j["rpe"][key];
        if (!e.contains("trans_m") || !e["trans_m"].is_object() || !e.contains("rot_deg") || !e["rot_deg"].is_object())
          throw IoError(path + ": rpe." + key + " needs objects trans_m and rot_deg");
        RpeRow row;
        row.delta = name;
        row.trans_rmse_m = opt_number(e["trans_m"], "rmse");
        row.trans_mean_m = opt_number(e["trans_m"], "mean");
        row.trans_median_m = opt_number(e["trans_m"], "median");
        row.trans_max_m = opt_number(e["trans_m"], "max");
        row.rot_rmse_deg = opt_number(e["rot_deg"], "rmse");
        row.rot_mean_deg = opt_number(e["rot_deg"], "mean");
        row.rot_median_deg = opt_number(e["rot_deg"], "median");
        row.rot_max_deg = opt_number(e["rot_deg"], "max");
        const double pairs = opt_number(e, "pairs");
        row.pairs = std::isfinite(pairs) && pairs > 0 ? static_cast<size_t>(pairs) : 0;
        r.rpe.push_back(row);
      }
    }
    if (j.contains("map_size") && j["map_size"].is_object()) {
      const auto& m = j["map_size"];
      MapSizeTable t;
      t.mesh_vertices = opt_count(m, "mesh_vertices", path);
      t.mesh_triangles = opt_count(m, "mesh_triangles", path);
      t.mesh_bytes = opt_count(m, "mesh_bytes", path);
      t.point_cloud_points = opt_count(m, "point_cloud_points", path);
      t.point_cloud_bytes = opt_count(m, "point_cloud_bytes", path);
      t.voxels_1cm = opt_count(m, "voxels_1cm", path);
      t.voxel_bytes = opt_count(m, "voxel_bytes", path);
      t.voxels_estimated = m.contains("voxels_1cm_estimated") && m["voxels_1cm_estimated"].is_boolean() &&
                           m["voxels_1cm_estimated"].get<bool>();
      r.map_size = t;
    }
    // `seamesh run` also reports the mesh under "mesh"; its bytes are those of mesh.ply.
    if (j.contains("mesh") && j["mesh"].is_object()) {
      if (!r.map_size) r.map_size = MapSizeTable{};
      if (!r.map_size->mesh_vertices) r.map_size->mesh_vertices = opt_count(j["mesh"], "vertices", path);
      if (!r.map_size->mesh_triangles) r.map_size->mesh_triangles = opt_count(j["mesh"], "triangles", path);
    }
    if (r.map_size && !r.map_size->mesh_bytes && has("mesh.ply"))
      r.map_size->mesh_bytes = static_cast<uint64_t>(fs::file_size(d / "mesh.ply", ec));
  }
  r.loop_closing = read_loop_closing(dir);
  if (fs::is_directory(d / "previews", ec)) {
    for (const auto& e : fs::directory_iterator(d / "previews", ec))
      if (e.is_regular_file() && e.path().extension() == ".png") r.preview_pngs.push_back(e.path().string());
    std::sort(r.preview_pngs.begin(), r.preview_pngs.end());
  }
  // Captions from summary.json's "previews" [{file, caption}], matched by file name.
  if (has("summary.json")) {
    const nlohmann::json j = parse_json_file((d / "summary.json").string());
    if (j.contains("previews") && j["previews"].is_array())
      for (const auto& png : r.preview_pngs) {
        std::string caption;
        for (const auto& e : j["previews"])
          if (e.is_object() && e.contains("file") && e["file"].is_string() && e.contains("caption") &&
              e["caption"].is_string() && fs::path(e["file"].get<std::string>()).filename() == fs::path(png).filename())
            caption = e["caption"].get<std::string>();
        r.preview_captions.push_back(caption);
      }
  }
  return r;
}

}  // namespace seamesh
