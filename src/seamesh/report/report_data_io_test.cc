#include "seamesh/report/report_data_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"

namespace seamesh {
namespace {

std::string make_run_dir() {
  const std::string dir = testing::make_temp_dir("report_data");
  std::ofstream(dir + "/timings.csv") << "frame,stamp,enhance_ms,track_ms,map_ms,total_ms\n"
                                         "0,10.0,1.5,20.0,5.0,26.5\n1,10.1,1.6,21.0,6.0,28.6\n";
  std::ofstream(dir + "/trajectory.tum") << "10.0 0 0 0 0 0 0 1\n10.1 0.1 0 0 0 0 0 1\n10.2 0.2 0 0 0 0 0 1\n";
  std::ofstream(dir + "/features.csv") << "frame,gftt_raw,gftt_enhanced\n0,100,250\n1,110,260\n";
  std::ofstream(dir + "/settings.yaml") << "%YAML:1.0\nMapping.lp_px: 8\n";
  std::ofstream(dir + "/summary.json")
      << R"({"dataset": "tum_fr1_rpy", "frames": 2, "enhance": "physical", "fps": 35.25,
            "camera": {"width": 640},
            "ate": {"rmse": 0.0249, "mean": 0.0181, "median": 0.0125, "std": 0.01, "min": 0.001, "max": 0.09, "matched": 3},
            "map_size": {"mesh_vertices": 17538, "point_cloud_points": 22833823, "voxels_1cm": 13997}})";
  std::filesystem::create_directories(dir + "/previews");
  cv::imwrite(dir + "/previews/b.png", cv::Mat(4, 4, CV_8UC3, cv::Scalar::all(0)));
  cv::imwrite(dir + "/previews/a.png", cv::Mat(4, 4, CV_8UC3, cv::Scalar::all(255)));
  return dir;
}

// Frames dropped before tracking have a row but no times: left out.
TEST(ReadReportData, TimingsLeaveOutFramesDroppedBeforeTracking) {
  const std::string dir = testing::make_temp_dir("report_drops");
  std::ofstream(dir + "/timings.csv")
      << "frame,stamp,enhance_ms,track_ms,map_ms,total_ms,latency_ms,queue_depth,drop\n"
         "0,10.0,1.5,20.0,5.0,26.5,22.0,0,none\n1,10.1,0,0,0,0,0,0,tracking_behind\n"
         "2,10.2,0,0,0,0,0,0,forced\n3,10.3,1.4,19.0,0,20.4,21.0,1,mapping_behind\n";
  const auto t = read_timings_csv(dir + "/timings.csv");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].frame, 0);
  EXPECT_EQ(t[1].frame, 3);  // tracked, only its meshing dropped
  EXPECT_DOUBLE_EQ(t[1].track_ms, 19.0);
}

TEST(ReadReportData, ReadsEveryFile) {
  const std::string dir = make_run_dir();
  const ReportData d = read_report_data(dir);
  EXPECT_EQ(d.dataset, "tum_fr1_rpy");
  ASSERT_EQ(d.timings.size(), 2u);
  EXPECT_EQ(d.timings[1].frame, 1);
  EXPECT_DOUBLE_EQ(d.timings[1].stamp_s, 10.1);
  EXPECT_DOUBLE_EQ(d.timings[1].enhance_ms, 1.6);
  EXPECT_DOUBLE_EQ(d.timings[1].track_ms, 21.0);
  EXPECT_DOUBLE_EQ(d.timings[1].map_ms, 6.0);
  EXPECT_EQ(d.estimate.size(), 3u);
  EXPECT_TRUE(d.ground_truth.empty());
  EXPECT_EQ(d.features.gftt_enhanced, (std::vector<double>{250, 260}));
  EXPECT_TRUE(d.features.orb_raw.empty());
  ASSERT_EQ(d.ate.size(), 1u);
  EXPECT_EQ(d.ate[0].name, "enhance: physical");
  EXPECT_DOUBLE_EQ(d.ate[0].rmse_m, 0.0249);
  EXPECT_EQ(d.ate[0].matched, 3u);
  ASSERT_TRUE(d.map_size.has_value());
  EXPECT_EQ(d.map_size->point_cloud_points, 22833823u);
  EXPECT_FALSE(d.map_size->mesh_bytes.has_value());
  EXPECT_NE(d.settings_text.find("Mapping.lp_px"), std::string::npos);
  ASSERT_EQ(d.preview_pngs.size(), 2u);
  EXPECT_NE(d.preview_pngs[0].find("a.png"), std::string::npos);
  // Scalars become facts; objects (camera, ate) do not.
  bool has_fps = false, has_camera = false;
  for (const auto& [k, v] : d.summary) {
    if (k == "fps") has_fps = v == "35.25";
    if (k == "camera") has_camera = true;
  }
  EXPECT_TRUE(has_fps);
  EXPECT_FALSE(has_camera);
  // And the whole thing renders, with the values in the tables.
  const std::string html = render_report_html(d);
  EXPECT_NE(html.find("0.024900"), std::string::npos);
  EXPECT_NE(html.find("22,833,823"), std::string::npos);
}

TEST(ReadReportData, MeshSizeFromTheMeshEntryAndMeshPly) {
  const std::string dir = testing::make_temp_dir("report_data_mesh");
  std::ofstream(dir + "/summary.json") << R"({"mesh": {"vertices": 120, "triangles": 200, "atlas_pages": 1},
                                              "map_size": {"keyframes": 4, "point_cloud_points": 5000, "voxels_1cm": 700}})";
  std::ofstream(dir + "/mesh.ply", std::ios::binary) << std::string(1234, 'x');
  const ReportData d = read_report_data(dir);
  ASSERT_TRUE(d.map_size.has_value());
  EXPECT_EQ(d.map_size->mesh_vertices, 120u);
  EXPECT_EQ(d.map_size->mesh_triangles, 200u);
  EXPECT_EQ(d.map_size->mesh_bytes, 1234u);
  EXPECT_EQ(d.map_size->point_cloud_points, 5000u);
  EXPECT_EQ(d.map_size->voxels_1cm, 700u);
}

TEST(ReadReportData, RpeRowsFromSummary) {
  const std::string dir = testing::make_temp_dir("report_data_rpe");
  std::ofstream(dir + "/summary.json") << R"({"rpe": {
    "delta_1_frame": {"trans_m": {"rmse": 0.01, "mean": 0.009, "median": 0.008, "max": 0.03},
                      "rot_deg": {"rmse": 0.7, "mean": 0.6, "median": 0.5, "max": 1.8}, "pairs": 59},
    "delta_1_s": null}})";
  const ReportData d = read_report_data(dir);
  ASSERT_EQ(d.rpe.size(), 1u);
  EXPECT_EQ(d.rpe[0].delta, "1 frame");
  EXPECT_DOUBLE_EQ(d.rpe[0].trans_rmse_m, 0.01);
  EXPECT_DOUBLE_EQ(d.rpe[0].rot_max_deg, 1.8);
  EXPECT_EQ(d.rpe[0].pairs, 59u);
  std::ofstream(dir + "/summary.json") << R"({"rpe": {"delta_1_s": {"pairs": 3}}})";
  try {
    read_report_data(dir);
    ADD_FAILURE() << "no error for an rpe entry without trans_m";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("rpe.delta_1_s"), std::string::npos) << e.what();
  }
}

TEST(ReadReportData, PreviewCaptionsFromSummary) {
  const std::string dir = testing::make_temp_dir("report_data_captions");
  std::filesystem::create_directories(dir + "/previews");
  for (const char* n : {"preview_0.png", "preview_1.png"})
    cv::imwrite(dir + "/previews/" + n, cv::Mat(4, 4, CV_8UC3, cv::Scalar(1, 2, 3)));
  std::ofstream(dir + "/summary.json") << R"({"previews": [{"file": "previews/preview_1.png", "caption": "from above"}]})";
  const ReportData d = read_report_data(dir);
  ASSERT_EQ(d.preview_pngs.size(), 2u);
  ASSERT_EQ(d.preview_captions.size(), 2u);
  EXPECT_EQ(d.preview_captions[0], "");  // not listed: the file name is shown
  EXPECT_EQ(d.preview_captions[1], "from above");
  EXPECT_NE(render_report_html(d).find("<figcaption>from above</figcaption>"), std::string::npos);
}

TEST(ReadReportData, NullAteAndMissingFilesAreFine) {
  const std::string dir = testing::make_temp_dir("report_data_min");
  std::ofstream(dir + "/summary.json") << R"({"frames": 5, "ate": null})";
  const ReportData d = read_report_data(dir);
  EXPECT_TRUE(d.ate.empty());
  EXPECT_TRUE(d.timings.empty());
  EXPECT_FALSE(d.map_size.has_value());
  EXPECT_NE(render_report_html(d).find("No ATE"), std::string::npos);
}

TEST(ReadReportData, LoopClosingFromSummaryAndOnlineTrajectory) {
  const std::string dir = make_run_dir();
  std::ofstream(dir + "/summary.json") << R"({"frames": 3, "loop_closing": {"enabled": true, "loops": 2, "merges": 1,
      "closures": [{"kind": "loop", "frame": 812, "stamp": 27.06, "keyframe": 143, "matched_keyframe": 3,
                    "matched_frame": 15, "inliers": 187, "correction_m": 0.412, "correction_deg": 3.1,
                    "time_ms": 35.2, "global_ba_ms": 410.0, "query_position": [1, 2, 3], "match_position": [1.5, 2, 3.25]},
                   {"kind": "merge", "frame": 900, "inliers": 60}]}})";
  std::ofstream(dir + "/trajectory_online.tum") << "10.0 0 0 0 0 0 0 1\n10.1 0.12 0 0 0 0 0 1\n";
  const ReportData d = read_report_data(dir);
  ASSERT_TRUE(d.loop_closing.has_value());
  const LoopClosingData& lc = *d.loop_closing;
  EXPECT_TRUE(lc.enabled);
  EXPECT_EQ(lc.loops, 2);
  EXPECT_EQ(lc.merges, 1);
  ASSERT_EQ(lc.closures.size(), 2u);
  const LoopClosureRow& c = lc.closures[0];
  EXPECT_EQ(c.kind, "loop");
  EXPECT_EQ(c.frame, 812);
  EXPECT_DOUBLE_EQ(c.stamp_s, 27.06);
  EXPECT_EQ(c.keyframe, 143);
  EXPECT_EQ(c.matched_keyframe, 3);
  EXPECT_EQ(c.matched_frame, 15);
  EXPECT_EQ(c.inliers, 187);
  EXPECT_DOUBLE_EQ(c.correction_m, 0.412);
  EXPECT_DOUBLE_EQ(c.correction_deg, 3.1);
  EXPECT_DOUBLE_EQ(c.time_ms, 35.2);
  EXPECT_DOUBLE_EQ(c.global_ba_ms, 410.0);
  ASSERT_TRUE(c.query_position && c.match_position);
  EXPECT_EQ(*c.match_position, Eigen::Vector3d(1.5, 2, 3.25));
  // A closure with fields left out reads them as not recorded.
  EXPECT_EQ(lc.closures[1].kind, "merge");
  EXPECT_EQ(lc.closures[1].matched_frame, -1);
  EXPECT_FALSE(lc.closures[1].query_position.has_value());
  EXPECT_TRUE(std::isnan(lc.closures[1].correction_m));
  ASSERT_EQ(lc.online.size(), 2u);
  EXPECT_DOUBLE_EQ(lc.online[1].T_world_cam.translation().x(), 0.12);
  // loop_closing is an object: not one of the facts at the top.
  for (const auto& [k, v] : d.summary) EXPECT_NE(k, "loop_closing");
  EXPECT_NE(render_report_html(d).find("<section id=\"loop-closure\">"), std::string::npos);
}

TEST(ReadReportData, OldFoldersAndLoopClosingOff) {
  const std::string dir = make_run_dir();  // no loop_closing key, no trajectory_online.tum
  EXPECT_FALSE(read_report_data(dir).loop_closing.has_value());
  EXPECT_FALSE(read_loop_closing(dir).has_value());
  std::ofstream(dir + "/summary.json") << R"({"loop_closing": {"enabled": false, "loops": 0, "merges": 0, "closures": []}})";
  auto lc = read_loop_closing(dir);
  ASSERT_TRUE(lc.has_value());
  EXPECT_FALSE(lc->enabled);
  EXPECT_TRUE(lc->closures.empty());
  EXPECT_TRUE(lc->online.empty());
  // Only the online trajectory: loop closing ran, nothing was closed.
  std::ofstream(dir + "/summary.json") << R"({"frames": 1})";
  std::ofstream(dir + "/trajectory_online.tum") << "10.0 0 0 0 0 0 0 1\n";
  lc = read_loop_closing(dir);
  ASSERT_TRUE(lc.has_value());
  EXPECT_TRUE(lc->enabled);
  EXPECT_EQ(lc->online.size(), 1u);
}

TEST(ReadReportData, MalformedLoopClosingNamesTheFileAndClosure) {
  const std::string dir = testing::make_temp_dir("report_data_loop");
  auto expect_error = [&](const std::string& json, const std::string& what) {
    std::ofstream(dir + "/summary.json") << json;
    try {
      read_report_data(dir);
      ADD_FAILURE() << "no error for " << json;
    } catch (const IoError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("summary.json"), std::string::npos) << m;
      EXPECT_NE(m.find(what), std::string::npos) << m;
    }
  };
  expect_error(R"({"loop_closing": [1, 2]})", "loop_closing must be an object");
  expect_error(R"({"loop_closing": {"closures": {"kind": "loop"}}})", "closures must be an array");
  expect_error(R"({"loop_closing": {"closures": [{"kind": "loop"}, {"kind": "relocalisation"}]}})",
               "closures[1].kind");
  expect_error(R"({"loop_closing": {"closures": [{"kind": "loop", "query_position": [1, 2]}]}})",
               "closures[0].query_position");
  expect_error(R"({"loop_closing": {"closures": [{"kind": "merge", "frame": "twelve"}]}})", "closures[0].frame");
  std::ofstream(dir + "/summary.json") << "{}";
  std::ofstream(dir + "/trajectory_online.tum") << "10.0 0 0\n";
  EXPECT_THROW(read_report_data(dir), IoError);
}

TEST(ReadReportData, MalformedFilesNameTheFileAndLine) {
  const std::string dir = make_run_dir();
  std::ofstream(dir + "/timings.csv") << "frame,stamp,enhance_ms,track_ms,map_ms\n0,1,2,3,4\n1,1,two,3,4\n";
  try {
    read_report_data(dir);
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("timings.csv:3"), std::string::npos) << e.what();
  }
  std::ofstream(dir + "/timings.csv") << "frame,stamp,track_ms\n";
  EXPECT_THROW(read_timings_csv(dir + "/timings.csv"), IoError);
  std::ofstream(dir + "/features.csv") << "frame,nothing\n0,1\n";
  EXPECT_THROW(read_features_csv(dir + "/features.csv"), IoError);
  std::ofstream(dir + "/timings.csv") << "frame,stamp,enhance_ms,track_ms,map_ms\n";
  std::ofstream(dir + "/features.csv") << "frame,orb_raw\n0,1\n";
  std::ofstream(dir + "/summary.json") << "{not json";
  EXPECT_THROW(read_report_data(dir), IoError);
  EXPECT_THROW(read_report_data(dir + "/nope"), IoError);
}

}  // namespace
}  // namespace seamesh
