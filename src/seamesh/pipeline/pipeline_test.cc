#include "seamesh/pipeline/pipeline.h"

#include <gtest/gtest.h>

#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"
#include "seamesh/io/trajectory_io.h"
#include "seamesh/mapping/mesh_readers.h"

namespace fs = std::filesystem;

namespace seamesh {
namespace {

std::string tum_dir() { return testing::shared_data_dir() + "/tum_fr1_rpy_150"; }

// The TUM sequence, except that the frames from `bad` on have a depth image
// half the size of their colour image (all of them: real-time mode may drop
// any one frame). Loading them succeeds, so the failure comes from inside the
// tracking stage (the tracker's frame check), not from the loader.
class TrackingFault final : public Dataset {
 public:
  TrackingFault(std::unique_ptr<Dataset> inner, size_t bad) : inner_(std::move(inner)), bad_(bad) {}
  std::string format() const override { return inner_->format(); }
  std::string root() const override { return inner_->root(); }
  size_t size() const override { return inner_->size(); }
  double stamp_s(size_t i) const override { return inner_->stamp_s(i); }
  std::optional<Trajectory> ground_truth() const override { return inner_->ground_truth(); }
  std::string color_relpath(size_t i) const override { return inner_->color_relpath(i); }
  RgbdFrame load(size_t i) const override {
    RgbdFrame f = inner_->load(i);
    if (i >= bad_) cv::resize(f.depth_m, f.depth_m, cv::Size(), 0.5, 0.5, cv::INTER_NEAREST);
    return f;
  }

 private:
  std::unique_ptr<Dataset> inner_;
  size_t bad_;
};

nlohmann::json read_json(const std::string& path) {
  std::ifstream f(path);
  return nlohmann::json::parse(f);
}

// A stage that throws part-way, in either mode: the other stages are stopped
// and joined (no std::terminate), the outputs of the frames before it are
// written with the error in summary.json, and the exception reaches the caller.
void expect_partial_output_after_tracking_failure(bool realtime, BadFramePolicy policy) {
  const Settings settings = Settings::load(SEAMESH_SETTINGS_DIR "/tum_fr1.yaml");
  const PinholeCamera cam = read_camera(settings);
  const TrackingFault ds(open_dataset(tum_dir()), 8);
  PipelineOptions o;
  o.realtime = realtime;
  // A quarter of the recorded rate: frames before the bad one reach the
  // tracker even in the ThreadSanitizer build on a loaded machine (several
  // times slower), so there are outputs to check.
  o.rate = 0.25;
  o.last_frame = 12;
  o.feature_stats_every = 0;
  o.preview_width = o.preview_height = 64;
  o.on_bad_frame = policy;  // a failure inside a stage is never skipped as a bad frame
  const std::string out = testing::make_temp_dir("pipeline_failure") + "/run";
  EXPECT_THROW(run_pipeline(ds, cam, settings, o, out), Error);
  for (const char* f : {"trajectory.tum", "mesh.ply", "summary.json", "report.html", "timings.csv"})
    EXPECT_TRUE(fs::exists(fs::path(out) / f)) << f;
  const nlohmann::json s = read_json(out + "/summary.json");
  ASSERT_TRUE(s["error"].is_object()) << s.dump();
  if (realtime) EXPECT_GE(s["error"]["frame"].get<int>(), 8);
  else EXPECT_EQ(s["error"]["frame"], 8);
  EXPECT_EQ(s["skipped_frames"], 0);
  // Frames 0..7 went through; real-time mode may drop some of them, and
  // count among its drops frames after 8 delivered while another was tracked.
  const size_t processed = s["processed"], dropped = s["dropped"];
  if (realtime) {
    EXPECT_LE(processed, 8u);
    EXPECT_GE(processed + dropped, 8u) << s.dump();
  } else {
    EXPECT_EQ(processed, 8u);
  }
  EXPECT_GT(s["tracked"].get<size_t>(), 0u);
}

TEST(Pipeline, TrackingFailureSequentialWritesFramesBefore) {
  SEAMESH_REQUIRE_DATA(tum_dir());
  expect_partial_output_after_tracking_failure(false, BadFramePolicy::kStop);
}

TEST(Pipeline, TrackingFailureRealtimeStopsAndJoinsThreads) {
  SEAMESH_REQUIRE_DATA(tum_dir());
  expect_partial_output_after_tracking_failure(true, BadFramePolicy::kSkip);
}

// Pipeline.drop_every drops the same frames in either mode, before
// tracking; each is counted, by reason, in summary.json and timings.csv.
void expect_forced_drops(bool realtime) {
  SEAMESH_REQUIRE_DATA(tum_dir());
  const Settings settings = Settings::load(SEAMESH_SETTINGS_DIR "/tum_fr1.yaml");
  const PinholeCamera cam = read_camera(settings);
  const auto ds = open_dataset(tum_dir());
  PipelineOptions o;
  o.realtime = realtime;
  o.last_frame = 12;
  o.drop_every = 3;
  // Real-time: checkpoints from the mesh stage's thread while frames are
  // tracked and their features counted (the ThreadSanitizer build runs this).
  o.save_every_keyframes = realtime ? 1 : 0;
  o.feature_stats_every = realtime ? 2 : 0;
  o.preview_width = o.preview_height = 64;
  const std::string out = testing::make_temp_dir("pipeline_drops") + "/run";
  const RunSummary r = run_pipeline(*ds, cam, settings, o, out);
  EXPECT_EQ(r.forced_drops, 4u);
  const nlohmann::json s = read_json(out + "/summary.json");
  EXPECT_EQ(s["drops"]["forced"], 4);
  const size_t behind = s["drops"]["tracking_behind"];
  EXPECT_EQ(s["processed"].get<size_t>() + behind, 8u) << s.dump();
  EXPECT_EQ(s["dropped"].get<size_t>(), 4u + behind);
  if (!realtime) {
    EXPECT_EQ(behind, 0u);
    EXPECT_EQ(s["drops"]["mapping_behind"], 0);
  }
  // timings.csv: a row per frame, in order; frames 2, 5, 8, 11 forced out.
  std::ifstream f(out + "/timings.csv");
  std::string line;
  std::getline(f, line);
  EXPECT_EQ(line, "frame,stamp,enhance_ms,track_ms,map_ms,total_ms,latency_ms,queue_depth,drop,rss_mb");
  int rows = 0;
  while (std::getline(f, line)) {
    const int frame = std::stoi(line.substr(0, line.find(',')));
    EXPECT_EQ(frame, rows) << line;
    std::vector<std::string> cells;
    for (size_t a = 0, b; a <= line.size(); a = b + 1) {
      b = std::min(line.find(',', a), line.size());
      cells.push_back(line.substr(a, b - a));
    }
    ASSERT_EQ(cells.size(), 10u) << line;
    const std::string drop = cells[8];
    if (frame % 3 == 2) {
      EXPECT_EQ(drop, "forced") << line;
    } else {
      EXPECT_NE(drop, "forced") << line;
    }
    // The resident set is sampled for every tracked frame.
    if (drop == "none") {
      EXPECT_GT(std::stod(cells[9]), 1.0) << line;
    }
    ++rows;
  }
  EXPECT_EQ(rows, 12);
  // The trajectory holds only frames that were tracked, none of the forced drops.
  EXPECT_EQ(r.tracked, s["tracked"].get<size_t>());
  EXPECT_LE(r.tracked, 8u);
}

TEST(Pipeline, ForcedDropsSequential) { expect_forced_drops(false); }
TEST(Pipeline, ForcedDropsRealtime) { expect_forced_drops(true); }

// A run over part of the sequence (--frames 20:40) evaluates against the
// ground truth of those frames only, reports RPE at 1 frame and 1 s, and
// leaves out the feature charts when nothing was enhanced.
TEST(Pipeline, ReportFitsAPartialRunWithoutEnhancement) {
  SEAMESH_REQUIRE_DATA(tum_dir());
  Settings settings = Settings::load(SEAMESH_SETTINGS_DIR "/tum_fr1.yaml");
  settings.set("Enhance.method", "none");
  const PinholeCamera cam = read_camera(settings);
  const auto ds = open_dataset(tum_dir());
  PipelineOptions o;
  o.first_frame = 20;
  o.last_frame = 60;
  o.feature_stats_every = 5;
  o.preview_width = 160;
  o.preview_height = 120;
  const std::string out = testing::make_temp_dir("pipeline_partial") + "/run";
  const RunSummary r = run_pipeline(*ds, cam, settings, o, out);
  ASSERT_TRUE(r.ate.has_value());
  EXPECT_LE(r.ate->matched, 40u);
  const Trajectory gt = read_tum(out + "/groundtruth_aligned.tum");
  ASSERT_FALSE(gt.empty());
  EXPECT_GE(gt.front().stamp_s, ds->stamp_s(20) - 0.01 - 1e-9);
  EXPECT_LE(gt.back().stamp_s, ds->stamp_s(59) + 0.01 + 1e-9);
  EXPECT_LT(gt.size(), ds->ground_truth()->size() / 2);
  const nlohmann::json s = read_json(out + "/summary.json");
  ASSERT_TRUE(s["rpe"]["delta_1_frame"].is_object()) << s["rpe"].dump();
  EXPECT_GT(s["rpe"]["delta_1_frame"]["pairs"].get<int>(), 20);
  EXPECT_GT(s["rpe"]["delta_1_frame"]["trans_m"]["rmse"].get<double>(), 0.0);
  ASSERT_TRUE(s["rpe"]["delta_1_s"].is_object()) << s["rpe"].dump();
  EXPECT_GE(s["rpe"]["delta_1_s"]["pairs"].get<int>(), 1);
  EXPECT_TRUE(s["ate"].is_object());  // the old key stays
  std::ifstream f(out + "/report.html");
  const std::string html((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_NE(html.find("id=\"rpe\""), std::string::npos);
  EXPECT_EQ(html.find("id=\"features\""), std::string::npos);
  EXPECT_NE(html.find("ATE over time"), std::string::npos);
  // Two previews, clearly different views.
  const cv::Mat a = cv::imread(out + "/previews/preview_0.png"), b = cv::imread(out + "/previews/preview_1.png");
  ASSERT_FALSE(a.empty());
  ASSERT_FALSE(b.empty());
  EXPECT_GT(cv::norm(a, b, cv::NORM_L1) / a.total(), 10.0);
}

// Pipeline.overlap runs the stages of the sequential mode on their own
// threads; every stage sees what it sees on one thread, so the trajectory
// and the mesh are the same, also with checkpoints written part-way by the
// mesh stage while tracking runs ahead. Same to rounding: heap addresses,
// and with them the alignment Eigen's reductions start from, differ from
// run to run (on one thread too, under address randomisation).
TEST(Pipeline, OverlappedStagesGiveTheOneThreadOutputs) {
  SEAMESH_REQUIRE_DATA(tum_dir());
  const Settings settings = Settings::load(SEAMESH_SETTINGS_DIR "/tum_fr1.yaml");
  const PinholeCamera cam = read_camera(settings);
  const auto ds = open_dataset(tum_dir());
  const std::string root = testing::make_temp_dir("pipeline_overlap");
  RunSummary runs[2];
  for (int overlap = 0; overlap < 2; ++overlap) {
    PipelineOptions o;
    o.overlap = overlap == 1;
    o.last_frame = 40;
    o.feature_stats_every = 10;
    o.save_every_keyframes = overlap == 1 ? 2 : 0;
    o.preview_width = o.preview_height = 64;
    runs[overlap] = run_pipeline(*ds, cam, settings, o, root + "/run" + std::to_string(overlap));
  }
  EXPECT_EQ(runs[0].tracked, runs[1].tracked);
  EXPECT_GT(runs[1].keyframes, 3);
  EXPECT_EQ(runs[0].keyframes, runs[1].keyframes);
  for (const char* f : {"trajectory.tum", "keyframes.tum", "trajectory_online.tum"}) {
    const Trajectory a = read_tum(root + "/run0/" + f), b = read_tum(root + "/run1/" + f);
    ASSERT_EQ(a.size(), b.size()) << f;
    for (size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].stamp_s, b[i].stamp_s) << f;
      EXPECT_LT((a[i].T_world_cam.matrix() - b[i].T_world_cam.matrix()).cwiseAbs().maxCoeff(), 1e-6) << f << " " << i;
    }
  }
  const TexturedMesh ma = read_ply(root + "/run0/mesh.ply"), mb = read_ply(root + "/run1/mesh.ply");
  ASSERT_EQ(ma.num_vertices(), mb.num_vertices());
  EXPECT_EQ(ma.num_faces(), mb.num_faces());
  EXPECT_GT(ma.num_faces(), 100u);
  for (size_t i = 0; i < ma.num_vertices(); ++i)
    EXPECT_LT((ma.positions[i] - mb.positions[i]).cwiseAbs().maxCoeff(), 1e-5f) << i;
  const nlohmann::json a = read_json(root + "/run0/summary.json"), b = read_json(root + "/run1/summary.json");
  EXPECT_EQ(a["map_size"], b["map_size"]);
  EXPECT_GT(a["map_size"]["voxels_1cm"].get<double>(), 0.0) << a["map_size"].dump();
}

TEST(PipelineOptions, RateAndDropEveryAreChecked) {
  const PipelineOptions d = read_pipeline_options(Settings());
  EXPECT_EQ(d.rate, 1.0);
  EXPECT_EQ(d.drop_every, 0);
  for (const char* bad : {"Pipeline.rate: 0\n", "Pipeline.rate: 200\n", "Pipeline.drop_every: 1\n",
                          "Pipeline.drop_every: -2\n"}) {
    try {
      read_pipeline_options(Settings::from_string(std::string("%YAML:1.0\n") + bad, "bad.yaml"));
      ADD_FAILURE() << bad;
    } catch (const SettingsError& e) {
      const std::string key = std::string(bad).substr(0, std::string(bad).find(':'));
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

TEST(PipelineOptions, OnBadFrameIsReadAndChecked) {
  EXPECT_EQ(read_pipeline_options(Settings()).on_bad_frame, BadFramePolicy::kStop);
  EXPECT_EQ(read_pipeline_options(Settings::from_string("%YAML:1.0\nPipeline.on_bad_frame: skip\n")).on_bad_frame,
            BadFramePolicy::kSkip);
  try {
    read_pipeline_options(Settings::from_string("%YAML:1.0\nPipeline.on_bad_frame: ignore\n", "bad.yaml"));
    FAIL();
  } catch (const SettingsError& e) {
    EXPECT_NE(std::string(e.what()).find("Pipeline.on_bad_frame"), std::string::npos) << e.what();
  }
}


// A live run (the ROS node's path): frames pushed through LiveRun, each one
// after the previous one's pose (so none is dropped), every frame's result
// observed on the tracking thread, the mesh observed, and a save part-way
// that writes a complete output folder while the run goes on.
TEST(Pipeline, LiveRunPushesFramesObservesResultsAndSaves) {
  SEAMESH_REQUIRE_DATA(tum_dir());
  const Settings settings = Settings::load(SEAMESH_SETTINGS_DIR "/tum_fr1.yaml");
  const PinholeCamera cam = read_camera(settings);
  const auto ds = open_dataset(tum_dir(), read_dataset_options(settings));
  const size_t n = 20;
  const std::string out = testing::make_temp_dir("pipeline_live") + "/run";
  const std::string saved = out + "/trajectory.tum";
  LiveRun live;
  std::mutex m;
  std::condition_variable cv;
  size_t pushed = 0, observed = 0, posed = 0, mapped = 0;
  bool saved_mid_run = false;
  live.next_frame = [&]() -> std::optional<RgbdFrame> {
    std::unique_lock<std::mutex> lock(m);
    cv.wait(lock, [&] { return observed == pushed; });
    if (pushed == n / 2) {
      lock.unlock();
      std::lock_guard<std::mutex> save_lock(live.save_mutex);
      EXPECT_TRUE((bool)live.save_now);
      live.save_now();
      saved_mid_run = fs::exists(out + "/summary.json") && fs::exists(saved);
      lock.lock();
    }
    if (pushed == n) return std::nullopt;
    return ds->load(pushed++);
  };
  live.on_tracked = [&](const RgbdFrame& f, const cv::Mat& enhanced, const std::optional<Pose>& T, bool) {
    std::lock_guard<std::mutex> lock(m);
    EXPECT_EQ((size_t)f.index, observed);
    EXPECT_EQ(enhanced.size(), f.color.size());
    posed += T.has_value();
    ++observed;
    cv.notify_all();
  };
  live.on_mapped = [&](const MeshMapper&) {
    std::lock_guard<std::mutex> lock(m);
    ++mapped;
  };
  Settings s = settings;
  s.set("Enhance.method", "none");
  const RunSummary r = run_pipeline_live(live, cam, s, read_pipeline_options(s), out);
  EXPECT_EQ(r.frames, n);
  EXPECT_EQ(r.processed, n);
  EXPECT_EQ(r.dropped, 0u);
  EXPECT_EQ(observed, n);
  EXPECT_GE(posed, n - 1);
  EXPECT_GT(mapped, 0u);
  EXPECT_TRUE(saved_mid_run);
  EXPECT_FALSE((bool)live.save_now);
  EXPECT_EQ(read_json(out + "/summary.json")["frames"], n);
}

}  // namespace
}  // namespace seamesh
