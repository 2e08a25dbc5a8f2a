#include "seamesh/report/report_data_io.h"

#include <gtest/gtest.h>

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

TEST(ReadReportData, NullAteAndMissingFilesAreFine) {
  const std::string dir = testing::make_temp_dir("report_data_min");
  std::ofstream(dir + "/summary.json") << R"({"frames": 5, "ate": null})";
  const ReportData d = read_report_data(dir);
  EXPECT_TRUE(d.ate.empty());
  EXPECT_TRUE(d.timings.empty());
  EXPECT_FALSE(d.map_size.has_value());
  EXPECT_NE(render_report_html(d).find("No ATE"), std::string::npos);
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
