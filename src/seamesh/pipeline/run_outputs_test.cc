#include "seamesh/pipeline/run_outputs.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <unistd.h>

#include "seamesh/core/testing.h"

namespace fs = std::filesystem;

namespace seamesh {
namespace {

// A dataset that only names itself (the writers read nothing else of it).
class NamedDataset final : public Dataset {
 public:
  std::string format() const override { return "tum"; }
  std::string root() const override { return "/data/some_sequence"; }
  size_t size() const override { return 0; }
  double stamp_s(size_t) const override { return 0; }
  std::optional<Trajectory> ground_truth() const override { return std::nullopt; }
  std::string color_relpath(size_t) const override { return ""; }
  RgbdFrame load(size_t) const override { return {}; }
};

std::string temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("seamesh_run_outputs_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

std::vector<std::vector<std::string>> read_csv(const std::string& path) {
  std::ifstream f(path);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(f, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.push_back("");
    rows.push_back(cells);
  }
  return rows;
}

// Four frames: 0 and 2 tracked and meshed, 1 dropped before tracking
// (forced), 3 tracked but not meshed (mapping behind).
std::vector<FrameRecord> records() {
  std::vector<FrameRecord> r(4);
  for (int i = 0; i < 4; ++i) {
    r[i].frame = i;
    r[i].stamp_s = 100.0 + 0.5 * i;
  }
  r[0].processed = r[0].tracked = r[0].mapped = true;
  r[0].enhance_ms = 2;
  r[0].track_ms = 10;
  r[0].local_mapping_ms = 1;
  r[0].map_ms = 5;
  r[0].inliers = 100;
  r[0].latency_ms = 20;
  r[0].state = TrackingState::kOk;
  r[0].reason = "ok, with a comma";
  r[0].method = "motion";
  r[0].features = 500;
  r[0].keyframe_id = 0;
  r[1].drop = kDropForced;
  r[1].enhance_ms = 1;
  r[2] = r[0];
  r[2].frame = 2;
  r[2].stamp_s = 101.0;
  r[2].enhance_ms = 4;
  r[2].track_ms = 20;
  r[2].map_ms = 7;
  r[2].inliers = 200;
  r[2].latency_ms = 40;
  r[2].keyframe_id = -1;
  r[3] = r[0];
  r[3].frame = 3;
  r[3].stamp_s = 101.5;
  r[3].enhance_ms = 6;
  r[3].track_ms = 30;
  r[3].mapped = false;
  r[3].map_ms = 0;
  r[3].inliers = 300;
  r[3].latency_ms = 60;
  r[3].drop = kDropMappingBehind;
  return r;
}

TEST(RunOutputs, TimingsCsvHasARowPerFrameThatReadsBack) {
  const std::string dir = temp_dir("timings");
  const std::string path = dir + "/timings.csv";
  write_timings_csv(path, records());
  const auto rows = read_csv(path);
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"frame", "stamp", "enhance_ms", "track_ms", "map_ms", "total_ms",
                                               "latency_ms", "queue_depth", "drop", "rss_mb"}));
  EXPECT_EQ(rows[1][0], "0");
  EXPECT_DOUBLE_EQ(std::stod(rows[1][1]), 100.0);
  EXPECT_DOUBLE_EQ(std::stod(rows[1][3]), 11.0);  // tracking and local mapping
  EXPECT_DOUBLE_EQ(std::stod(rows[1][5]), 18.0);  // total
  EXPECT_EQ(rows[1][8], "none");
  EXPECT_EQ(rows[2][8], "forced");
  EXPECT_EQ(rows[4][8], "mapping_behind");
  EXPECT_DOUBLE_EQ(std::stod(rows[4][1]), 101.5);
  fs::remove_all(dir);
}

TEST(RunOutputs, TrackingCsvHasTheProcessedFramesOnly) {
  const std::string dir = temp_dir("tracking");
  const std::string path = dir + "/tracking.csv";
  auto recs = records();
  recs[2].event = "loop";
  recs[3].track_cpu_ms = 25;
  recs[3].map_wait_ms = 4.5;
  recs[3].core_wait_ms = 2.25;
  recs[3].depth_pairs = 612;
  write_tracking_csv(path, recs, "luma");
  const auto rows = read_csv(path);
  ASSERT_EQ(rows.size(), 4u);  // header, frames 0, 2, 3
  ASSERT_EQ(rows[0].size(), 19u);
  EXPECT_EQ(rows[0][14], "event");
  EXPECT_EQ(rows[0][16], "map_wait_ms");
  EXPECT_EQ(rows[0][17], "core_wait_ms");
  EXPECT_EQ(rows[0][18], "depth_pairs");
  EXPECT_EQ(rows[1][0], "0");
  EXPECT_EQ(rows[2][0], "2");
  EXPECT_EQ(rows[3][0], "3");
  for (size_t i = 1; i < rows.size(); ++i) ASSERT_EQ(rows[i].size(), 19u) << "row " << i;
  EXPECT_EQ(rows[3][18], "612");
  EXPECT_EQ(rows[1][18], "0");
  EXPECT_EQ(rows[1][2], to_string(TrackingState::kOk));
  EXPECT_EQ(rows[1][3], "ok; with a comma");  // a comma in the reason would split the row
  EXPECT_EQ(rows[1][4], "500");
  EXPECT_EQ(rows[1][6], "100");
  EXPECT_EQ(rows[1][10], "luma");
  EXPECT_EQ(rows[1][13], "motion");
  EXPECT_EQ(rows[2][7], "-1");
  EXPECT_EQ(rows[1][14], "");
  EXPECT_EQ(rows[2][14], "loop");
  EXPECT_DOUBLE_EQ(std::stod(rows[3][15]), 25.0);
  EXPECT_DOUBLE_EQ(std::stod(rows[3][16]), 4.5);
  EXPECT_DOUBLE_EQ(std::stod(rows[3][17]), 2.25);
  fs::remove_all(dir);
}

TEST(RunOutputs, SummaryCountsDropsAndTakesMediansOverTheRightFrames) {
  RunSummary s;
  s.dropped = 99;  // recounted
  summarise_records(records(), &s);
  EXPECT_EQ(s.dropped, 1u);
  EXPECT_EQ(s.forced_drops, 1u);
  EXPECT_EQ(s.map_dropped, 1u);
  EXPECT_DOUBLE_EQ(s.median_enhance_ms, 4.0);  // processed frames 0, 2, 3
  EXPECT_DOUBLE_EQ(s.median_track_ms, 21.0);
  EXPECT_DOUBLE_EQ(s.median_map_ms, 6.0);  // meshed frames 0, 2
  EXPECT_DOUBLE_EQ(s.median_inliers, 200.0);
  EXPECT_DOUBLE_EQ(s.median_latency_ms, 40.0);
  EXPECT_NEAR(s.p99_latency_ms, 40.0 + 0.98 * 20.0, 1e-9);
  RunSummary none;
  summarise_records({}, &none);
  EXPECT_EQ(none.median_total_ms, 0.0);
}

TEST(RunOutputs, SummaryJsonReadsBackToTheSameValues) {
  const std::string dir = temp_dir("summary");
  const std::string path = dir + "/summary.json";
  const NamedDataset ds;
  MapSizeCounter map_size;
  RunContext c;
  c.dataset = &ds;
  c.camera = PinholeCamera(640, 480, 520, 521, 319.5, 239.5);
  c.options.realtime = true;
  c.options.rate = 2.0;
  c.mesh.vertices = 1234;
  c.mesh.triangles = 2345;
  c.mesh.pages = 3;
  c.map_size = &map_size;
  RunSummary s;
  s.enhance_method = "physical";
  s.frames = 4;
  s.processed = 3;
  s.tracked = 3;
  s.keyframes = 2;
  s.wall_s = 1.5;
  summarise_records(records(), &s);
  s.error = RunError{7, "bad frame"};
  write_summary_json(path, s, c);
  std::ifstream f(path);
  const nlohmann::json j = nlohmann::json::parse(f);
  EXPECT_EQ(j["dataset"], "/data/some_sequence");
  EXPECT_EQ(j["format"], "tum");
  EXPECT_EQ(j["enhance"], "physical");
  EXPECT_EQ(j["mode"], "realtime");
  EXPECT_EQ(j["rate"], 2.0);
  EXPECT_EQ(j["camera"]["fy"], 521.0);
  EXPECT_EQ(j["frames"], 4);
  EXPECT_EQ(j["processed"], 3);
  EXPECT_EQ(j["dropped"], 1);
  EXPECT_EQ(j["drops"]["forced"], 1);
  EXPECT_EQ(j["drops"]["tracking_behind"], 0);
  EXPECT_EQ(j["drops"]["mapping_behind"], 1);
  EXPECT_EQ(j["latency_ms"]["median"], 40.0);
  EXPECT_EQ(j["error"]["frame"], 7);
  EXPECT_EQ(j["error"]["message"], "bad frame");
  EXPECT_EQ(j["keyframes"], 2);
  EXPECT_EQ(j["mesh"]["vertices"], 1234);
  EXPECT_EQ(j["mesh"]["triangles"], 2345);
  EXPECT_EQ(j["mesh"]["atlas_pages"], 3);
  EXPECT_EQ(j["median_ms"]["map"], 6.0);
  EXPECT_EQ(j["median_inliers"], 200.0);
  EXPECT_EQ(j["wall_s"], 1.5);
  EXPECT_TRUE(j["ate"].is_null());
  fs::remove_all(dir);
}

TEST(RunOutputs, NoPreviewsOfAnEmptyMesh) {
  const std::string dir = temp_dir("previews");
  const MeshMapper mapper(PinholeCamera(64, 48, 50, 50, 31.5, 23.5), MappingOptions{});
  EXPECT_TRUE(write_previews(dir, mapper, 80, 60).empty());
  EXPECT_FALSE(fs::exists(dir + "/previews"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace seamesh
