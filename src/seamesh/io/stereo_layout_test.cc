#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"
#include "seamesh/io/dataset.h"

namespace fs = std::filesystem;

namespace seamesh {
namespace {

void write_image(const std::string& path, int w, int h, int grey, int channels = 3) {
  fs::create_directories(fs::path(path).parent_path());
  cv::imwrite(path, cv::Mat(h, w, channels == 3 ? CV_8UC3 : CV_8UC1, cv::Scalar::all(grey)));
}

TEST(StereoLayouts, EurocPairsCam0AndCam1ByStamp) {
  const std::string dir = testing::make_temp_dir("euroc");
  const std::string mav = dir + "/mav0";
  // cam1 lacks the third stamp: that frame is skipped. Grey images read as BGR.
  for (const char* cam : {"cam0", "cam1"}) {
    fs::create_directories(mav + "/" + cam + "/data");
    std::ofstream csv(mav + "/" + cam + "/data.csv");
    csv << "#timestamp [ns],filename\n";
    for (long long t : {1403636579763555584LL, 1403636579813555456LL, 1403636579863555584LL}) {
      if (std::string(cam) == "cam1" && t == 1403636579863555584LL) continue;
      csv << t << "," << t << ".png\n";
      write_image(mav + "/" + cam + "/data/" + std::to_string(t) + ".png", 8, 6, cam[3] == '0' ? 10 : 20, 1);
    }
  }
  EXPECT_EQ(detect_dataset_format(dir), "euroc");
  auto ds = open_dataset(dir);
  ASSERT_EQ(ds->size(), 2u);
  EXPECT_TRUE(ds->has_right());
  EXPECT_FALSE(ds->has_depth());
  EXPECT_NEAR(ds->stamp_s(1) - ds->stamp_s(0), 0.05, 1e-6);
  const RgbdFrame f = ds->load(1);
  EXPECT_EQ(f.color.type(), CV_8UC3);
  EXPECT_EQ(f.color.at<cv::Vec3b>(0, 0)[0], 10);
  EXPECT_EQ(f.right.at<cv::Vec3b>(0, 0)[0], 20);
  EXPECT_EQ(f.depth_m.size(), f.color.size());
  EXPECT_TRUE(std::isnan(f.depth_m.at<float>(0, 0)));
  // A malformed list names the file and line.
  std::ofstream(mav + "/cam1/data.csv") << "#timestamp [ns],filename\nabc,x.png\n";
  try {
    open_dataset(dir);
    ADD_FAILURE();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("cam1/data.csv:2"), std::string::npos) << e.what();
  }
}

TEST(StereoLayouts, LeftRightFolderWithOptionalDepthAndStamps) {
  const std::string dir = testing::make_temp_dir("stereo_folder");
  for (int i = 0; i < 3; ++i) {
    write_image(dir + "/left/" + std::to_string(i) + ".png", 8, 6, 30);
    write_image(dir + "/right/" + std::to_string(i) + ".png", 8, 6, 40);
  }
  std::ofstream(dir + "/times.txt") << "0.0\n0.1\n0.25\n";
  EXPECT_EQ(detect_dataset_format(dir), "stereo");
  auto ds = open_dataset(dir);
  ASSERT_EQ(ds->size(), 3u);
  EXPECT_DOUBLE_EQ(ds->stamp_s(2), 0.25);
  EXPECT_FALSE(ds->has_depth());
  EXPECT_EQ(ds->load(2).right.at<cv::Vec3b>(0, 0)[0], 40);
  // A right image of another size names both files.
  write_image(dir + "/right/1.png", 4, 6, 40);
  try {
    ds->load(1);
    ADD_FAILURE();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("right/1.png"), std::string::npos) << e.what();
  }
  // Unequal counts are refused.
  write_image(dir + "/right/3.png", 8, 6, 40);
  EXPECT_THROW(open_dataset(dir), IoError);
}

TEST(StereoLayouts, RgbdFolderWithRightImagesIsBoth) {
  const std::string dir = testing::make_temp_dir("rgbd_right");
  for (int i = 0; i < 2; ++i) {
    const std::string n = std::to_string(i) + ".png";
    write_image(dir + "/rgb/" + n, 8, 6, 50);
    fs::create_directories(dir + "/depth");
    cv::imwrite(dir + "/depth/" + n, cv::Mat(6, 8, CV_16U, cv::Scalar(2000)));
    write_image(dir + "/right/" + n, 8, 6, 60);
  }
  auto ds = open_dataset(dir);
  EXPECT_EQ(ds->format(), "folder");
  EXPECT_TRUE(ds->has_right());
  EXPECT_TRUE(ds->has_depth());
  const RgbdFrame f = ds->load(0);
  EXPECT_FLOAT_EQ(f.depth_m.at<float>(0, 0), 2.0f);
  EXPECT_EQ(f.right.at<cv::Vec3b>(0, 0)[0], 60);
  // Right images for some frames only: an error naming the first without.
  fs::remove(dir + "/right/1.png");
  try {
    open_dataset(dir);
    ADD_FAILURE();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("1.png"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace seamesh
