#include "seamesh/io/dataset.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>

#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"
#include "seamesh/core/testing_log.h"
#include "seamesh/io/depth_image.h"
#include "seamesh/io/trajectory_io.h"

namespace fs = std::filesystem;

namespace seamesh {
namespace {

std::string tum_dir() { return testing::shared_data_dir() + "/tum_fr1_rpy_150"; }

TEST(TumDataset, ReadsRealSequence) {
  SEAMESH_REQUIRE_DATA(tum_dir());
  auto ds = open_dataset(tum_dir());
  EXPECT_EQ(ds->format(), "tum");
  // 150 RGB and 150 depth images; associate.py pairs almost all within 0.02 s.
  EXPECT_GE(ds->size(), 140u);
  EXPECT_LE(ds->size(), 150u);
  for (size_t i = 1; i < ds->size(); ++i) EXPECT_GT(ds->stamp_s(i), ds->stamp_s(i - 1));
  const RgbdFrame f = ds->load(0);
  // fr1/rpy frame 0: rgb 1305031229.528748, depth 1305031229.528784.
  EXPECT_NEAR(f.depth_stamp_s - f.stamp_s, 0.000036, 1e-6);
  EXPECT_EQ(f.color.type(), CV_8UC3);
  EXPECT_EQ(f.depth_m.type(), CV_32FC1);
  EXPECT_EQ(f.color.size(), cv::Size(640, 480));
  const double med = median_depth_m(f.depth_m);
  EXPECT_GT(med, 0.3);
  EXPECT_LT(med, 4.0);
  ASSERT_TRUE(ds->ground_truth().has_value());
  EXPECT_GT(ds->ground_truth()->size(), 100u);
}

TEST(TumDataset, AssociationsFileAndMissingImage) {
  SEAMESH_REQUIRE_DATA(tum_dir());
  const std::string dir = testing::make_temp_dir("tum_assoc");
  // A two-frame dataset pointing at the real images, with one missing file.
  auto real = open_dataset(tum_dir());
  const RgbdFrame f0 = real->load(0);
  fs::create_directories(dir + "/rgb");
  fs::create_directories(dir + "/depth");
  fs::copy_file(f0.color_path, dir + "/rgb/a.png");
  fs::copy_file(f0.depth_path, dir + "/depth/a.png");
  std::ofstream(dir + "/assoc.txt") << "1.0 rgb/a.png 1.001 depth/a.png\n2.0 rgb/missing.png 2.0 depth/a.png\n";
  DatasetOptions o;
  o.associations = "assoc.txt";
  auto ds = open_dataset(dir, o);
  ASSERT_EQ(ds->size(), 2u);
  EXPECT_NO_THROW(ds->load(0));
  try {
    ds->load(1);
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.png"), std::string::npos);
  }
}

// A small TUM folder of three synthetic frames at stamps 1, 2, 3.
std::string small_tum(const std::string& tag) {
  const std::string root = testing::make_temp_dir(tag);
  fs::create_directories(root + "/rgb");
  fs::create_directories(root + "/depth");
  std::ofstream rgb(root + "/rgb.txt"), depth(root + "/depth.txt");
  rgb << "# colour images\n";
  for (int i = 1; i <= 3; ++i) {
    cv::imwrite(root + "/rgb/" + std::to_string(i) + ".png", cv::Mat(48, 64, CV_8UC3, cv::Scalar(i, i, i)));
    cv::imwrite(root + "/depth/" + std::to_string(i) + ".png", cv::Mat(48, 64, CV_16UC1, cv::Scalar(5000)));
    rgb << i << ".0 rgb/" << i << ".png\n";
    depth << i << ".0 depth/" << i << ".png\n";
  }
  return root;
}

// A repeated stamp in rgb.txt dropped a frame with only an info line.
TEST(TumDataset, RepeatedStampInAListWarnsNamingFileAndLine) {
  const std::string root = small_tum("tum_dup");
  std::ofstream(root + "/rgb.txt", std::ios::app) << "2.0 rgb/2.png\n";
  std::unique_ptr<Dataset> ds;
  const std::string log = testing::captured_log([&] { ds = open_dataset(root); });
  EXPECT_EQ(ds->size(), 3u);
  EXPECT_NE(log.find(root + "/rgb.txt:5"), std::string::npos) << log;
  EXPECT_NE(log.find("line 3"), std::string::npos) << log;
  EXPECT_EQ(log.find("depth.txt"), std::string::npos) << log;
}

// rgb.txt without depth.txt (or the reverse) is a broken TUM folder: it used
// to be read as the folder layout, stamps from Camera.fps and no ground truth.
TEST(TumDataset, OneListWithoutTheOtherIsRefused) {
  for (const char* missing : {"depth.txt", "rgb.txt"}) {
    const std::string root = small_tum("tum_one_list");
    fs::remove(root + "/" + missing);
    for (const char* format : {"auto", "tum"}) {
      DatasetOptions o;
      o.format = format;
      try {
        open_dataset(root, o);
        ADD_FAILURE() << missing << " missing, format " << format << ": accepted";
      } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find(root), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find(std::string("no ") + missing), std::string::npos) << e.what();
      }
      EXPECT_THROW(detect_dataset_format(root), IoError);
    }
    // Asked for by name, the folder layout still pairs rgb/ and depth/.
    DatasetOptions folder;
    folder.format = "folder";
    EXPECT_EQ(open_dataset(root, folder)->size(), 3u);
  }
}

TEST(TumDataset, MirrorWritesSameLayout) {
  SEAMESH_REQUIRE_DATA(tum_dir());
  auto ds = open_dataset(tum_dir());
  const std::string out = testing::make_temp_dir("mirror") + "/copy";
  DatasetMirror mirror(*ds, out);
  cv::Mat img = ds->load(0).color.clone();
  img.setTo(cv::Scalar(10, 20, 30));
  mirror.write_color(0, img);
  EXPECT_FALSE(fs::exists(out));  // nothing under the final name before commit()
  EXPECT_TRUE(fs::exists(mirror.work_dir() + "/rgb.txt"));
  mirror.commit();
  EXPECT_FALSE(fs::exists(mirror.work_dir()));
  EXPECT_TRUE(fs::exists(out + "/rgb.txt"));
  EXPECT_TRUE(fs::exists(out + "/groundtruth.txt"));
  EXPECT_TRUE(fs::exists(out + "/" + ds->color_relpath(0)));
  EXPECT_FALSE(fs::exists(out + "/" + ds->color_relpath(1)));  // colour images are the caller's to write
  const cv::Mat back = cv::imread(out + "/" + ds->color_relpath(0));
  EXPECT_EQ(back.at<cv::Vec3b>(5, 5), cv::Vec3b(10, 20, 30));
  EXPECT_THROW(DatasetMirror(*ds, tum_dir() + "/inside"), IoError);
  EXPECT_FALSE(fs::exists(tum_dir() + "/inside"));  // refused before anything is created
}

// A sequence whose depth/ is a link to another copy's (a replay, a
// re-association) is copied with its depth images; a link back up to the
// sequence's own folder does not loop.
TEST(TumDataset, MirrorFollowsLinkedFoldersOnce) {
  SEAMESH_REQUIRE_DATA(tum_dir());
  const std::string parent = testing::make_temp_dir("mirror_links");
  const std::string seq = parent + "/seq";
  fs::create_directories(seq + "/rgb");
  for (const char* f : {"rgb.txt", "depth.txt", "associations.txt", "groundtruth.txt"})
    if (fs::exists(tum_dir() + "/" + f)) fs::copy_file(tum_dir() + "/" + f, seq + "/" + f);
  for (const auto& e : fs::directory_iterator(tum_dir() + "/rgb")) fs::copy_file(e.path(), fs::path(seq) / "rgb" / e.path().filename());
  fs::create_directory_symlink(fs::absolute(tum_dir() + "/depth"), seq + "/depth");
  fs::create_directory_symlink("..", seq + "/rgb/up");
  auto ds = open_dataset(seq);
  DatasetMirror mirror(*ds, parent + "/copy");
  mirror.commit();
  const std::string depth0 = ds->load(0).depth_path;
  const std::string rel = fs::path(depth0).lexically_relative(seq).string();
  EXPECT_TRUE(fs::is_regular_file(parent + "/copy/" + rel)) << rel;
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(parent + "/copy/depth")) n += e.is_regular_file();
  EXPECT_EQ(n, static_cast<size_t>(std::distance(fs::directory_iterator(tum_dir() + "/depth"), fs::directory_iterator())));
}

// A mirror given up before commit() (a frame failed) leaves no half dataset:
// a new folder does not appear, an existing one keeps its files.
TEST(TumDataset, MirrorWithoutCommitLeavesNothing) {
  SEAMESH_REQUIRE_DATA(tum_dir());
  auto ds = open_dataset(tum_dir());
  const std::string parent = testing::make_temp_dir("mirror_abort");
  const cv::Mat img = ds->load(0).color;
  std::string work;
  {
    DatasetMirror mirror(*ds, parent + "/copy");
    mirror.write_color(0, img);
    work = mirror.work_dir();
    EXPECT_TRUE(fs::exists(work));
  }
  EXPECT_FALSE(fs::exists(work));
  EXPECT_FALSE(fs::exists(parent + "/copy"));
  EXPECT_TRUE(fs::is_empty(parent));

  // An existing folder: untouched until commit(), then the copy's files
  // replace their namesakes and the others stay.
  const std::string existing = parent + "/existing";
  fs::create_directories(existing);
  std::ofstream(existing + "/notes.txt") << "mine\n";
  std::ofstream(existing + "/rgb.txt") << "old\n";
  {
    DatasetMirror mirror(*ds, existing + "/");
    mirror.write_color(0, img);
  }
  EXPECT_FALSE(fs::exists(existing + "/" + ds->color_relpath(0)));
  {
    DatasetMirror mirror(*ds, existing);
    mirror.write_color(0, img);
    mirror.commit();
  }
  EXPECT_TRUE(fs::exists(existing + "/notes.txt"));
  EXPECT_TRUE(fs::exists(existing + "/" + ds->color_relpath(0)));
  EXPECT_GT(fs::file_size(existing + "/rgb.txt"), 10u);
  for (const auto& e : fs::directory_iterator(parent))
    EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos) << e.path();
}

// A small FLSea-shaped fixture: dive folder nested twice, float TIFF depth.
TEST(FlseaDataset, NestedDiveWithFloatDepth) {
  const std::string root = testing::make_temp_dir("flsea");
  const std::string dive = root + "/canyons/flatiron/flatiron";
  fs::create_directories(dive + "/imgs");
  fs::create_directories(dive + "/depth");
  for (int i = 0; i < 3; ++i) {
    const std::string ts = std::to_string(16181000000000000LL + i * 1000000LL);
    cv::Mat rgb(608, 968, CV_8UC3, cv::Scalar(40 * i, 100, 200));
    cv::imwrite(dive + "/imgs/" + ts + ".tiff", rgb);
    cv::Mat d(608, 968, CV_32FC1, cv::Scalar(3.5f));
    d.at<float>(0, 0) = 0.f;  // invalid
    if (i < 2) cv::imwrite(dive + "/depth/" + ts + "_SeaErra_abs_depth.tif", d);
  }
  auto ds = open_dataset(root + "/canyons/flatiron");
  EXPECT_EQ(ds->format(), "flsea");
  ASSERT_EQ(ds->size(), 2u);  // the third image has no depth
  EXPECT_NEAR(ds->stamp_s(1) - ds->stamp_s(0), 0.1, 1e-6);
  EXPECT_NEAR(ds->stamp_s(0), 1618100000.0, 1e-3);
  const RgbdFrame f = ds->load(0);
  EXPECT_TRUE(std::isnan(f.depth_m.at<float>(0, 0)));
  EXPECT_FLOAT_EQ(f.depth_m.at<float>(10, 10), 3.5f);
}

TEST(FolderDataset, SortedPairsAndMismatch) {
  const std::string root = testing::make_temp_dir("folder");
  fs::create_directories(root + "/rgb");
  fs::create_directories(root + "/depth");
  for (int i = 0; i < 3; ++i) {
    cv::imwrite(root + "/rgb/" + std::to_string(i) + ".png", cv::Mat(48, 64, CV_8UC3, cv::Scalar(i, i, i)));
    cv::Mat d(48, 64, CV_16UC1, cv::Scalar(2000 + i));
    cv::imwrite(root + "/depth/" + std::to_string(i) + ".png", d);
  }
  DatasetOptions o;
  o.fps = 10;
  auto ds = open_dataset(root, o);
  EXPECT_EQ(ds->format(), "folder");
  ASSERT_EQ(ds->size(), 3u);
  EXPECT_DOUBLE_EQ(ds->stamp_s(2), 0.2);
  EXPECT_FLOAT_EQ(ds->load(1).depth_m.at<float>(3, 3), 2.001f);  // default factor 1000 for folders
  cv::imwrite(root + "/depth/3.png", cv::Mat(48, 64, CV_16UC1, cv::Scalar(1)));
  EXPECT_THROW(open_dataset(root), IoError);
}

// Only the first frame is opened with the dataset; every later depth image is
// checked for its type as it is loaded, and one that is not 16-bit
// single-channel or float is named with what it is (it used to be read as
// grey / DepthMapFactor, every pixel invalid, without a word).
// depth_to_u16 writes what load_depth_image reads back: rounded to the
// factor's step, no depth as 0, and a depth too far for 16 bits as no depth.
TEST(DepthImage, SixteenBitRoundTrip) {
  cv::Mat m(2, 4, CV_32FC1);
  m.at<float>(0, 0) = 1.23456f;
  m.at<float>(0, 1) = std::nanf("");
  m.at<float>(0, 2) = 0.0f;
  m.at<float>(0, 3) = -1.0f;
  m.at<float>(1, 0) = 13.0f;   // 65000 at 5000 per metre: fits
  m.at<float>(1, 1) = 13.2f;   // 66000: does not
  m.at<float>(1, 2) = std::numeric_limits<float>::infinity();
  m.at<float>(1, 3) = 0.00011f;  // 0.55 rounds to 1
  size_t overflow = 0;
  const cv::Mat u = depth_to_u16(m, 5000.0, &overflow);
  ASSERT_EQ(u.type(), CV_16UC1);
  EXPECT_EQ(u.at<uint16_t>(0, 0), 6173);
  EXPECT_EQ(u.at<uint16_t>(0, 1), 0);
  EXPECT_EQ(u.at<uint16_t>(0, 2), 0);
  EXPECT_EQ(u.at<uint16_t>(0, 3), 0);
  EXPECT_EQ(u.at<uint16_t>(1, 0), 65000);
  EXPECT_EQ(u.at<uint16_t>(1, 1), 0);
  EXPECT_EQ(u.at<uint16_t>(1, 2), 0);
  EXPECT_EQ(u.at<uint16_t>(1, 3), 1);
  EXPECT_EQ(overflow, 1u);
  const std::string path = testing::make_temp_dir("depth_round_trip") + "/d.png";
  ASSERT_TRUE(cv::imwrite(path, u));
  const cv::Mat back = load_depth_image(path, 5000.0);
  EXPECT_NEAR(back.at<float>(0, 0), 1.23456f, 0.5 / 5000.0);
  EXPECT_FLOAT_EQ(back.at<float>(1, 0), 13.0f);
  EXPECT_TRUE(std::isnan(back.at<float>(0, 1)));
  EXPECT_TRUE(std::isnan(back.at<float>(1, 1)));
  EXPECT_THROW(depth_to_u16(cv::Mat(2, 2, CV_16UC1), 5000.0), Error);
  EXPECT_THROW(depth_to_u16(m, 0.0), Error);
}

TEST(FolderDataset, DepthOfTheWrongTypeIsNamed) {
  const std::string root = testing::make_temp_dir("folder_depth_type");
  fs::create_directories(root + "/rgb");
  fs::create_directories(root + "/depth");
  const cv::Mat bad[] = {cv::Mat(48, 64, CV_16UC1, cv::Scalar(2000)), cv::Mat(48, 64, CV_8UC3, cv::Scalar(9, 9, 9)),
                         cv::Mat(48, 64, CV_8UC1, cv::Scalar(9)), cv::Mat(48, 64, CV_16UC3, cv::Scalar(2000, 0, 0))};
  for (int i = 0; i < 4; ++i) {
    cv::imwrite(root + "/rgb/" + std::to_string(i) + ".png", cv::Mat(48, 64, CV_8UC3, cv::Scalar(i, i, i)));
    cv::imwrite(root + "/depth/" + std::to_string(i) + ".png", bad[i]);
  }
  auto ds = open_dataset(root);
  ASSERT_EQ(ds->size(), 4u);
  EXPECT_NO_THROW(ds->load(0));
  const char* want[] = {"", "8-bit with 3 channels", "8-bit with 1 channel;", "16-bit with 3 channels"};
  for (int i = 1; i < 4; ++i) {
    try {
      ds->load(i);
      ADD_FAILURE() << "frame " << i << " accepted";
    } catch (const IoError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("frame " + std::to_string(i)), std::string::npos) << msg;
      EXPECT_NE(msg.find("depth/" + std::to_string(i) + ".png"), std::string::npos) << msg;
      EXPECT_NE(msg.find(want[i]), std::string::npos) << msg;
      EXPECT_NE(msg.find("expected 16-bit single-channel"), std::string::npos) << msg;
    }
  }
  // Float metres, 32- or 64-bit, are depth too.
  const std::string tif = root + "/metres.tif";
  cv::imwrite(tif, cv::Mat(8, 8, CV_32FC1, cv::Scalar(2.5f)));
  EXPECT_FLOAT_EQ(load_depth_image(tif, 5000).at<float>(3, 3), 2.5f);
}

TEST(FolderDataset, SizeMismatchNamesBothFiles) {
  const std::string root = testing::make_temp_dir("folder_bad");
  fs::create_directories(root + "/rgb");
  fs::create_directories(root + "/depth");
  cv::imwrite(root + "/rgb/0.png", cv::Mat(48, 64, CV_8UC3, cv::Scalar(1, 2, 3)));
  cv::imwrite(root + "/depth/0.png", cv::Mat(40, 64, CV_16UC1, cv::Scalar(1000)));
  try {
    open_dataset(root);
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("rgb/0.png"), std::string::npos);
  }
}

TEST(IclDataset, GroundTruthIsNotMirrored) {
  // ICL-NUIM TUM-compatible fixture: associations depth first, stamps are
  // indices, poses in POV-Ray's y-up world.
  const std::string root = testing::make_temp_dir("icl");
  fs::create_directories(root + "/rgb");
  fs::create_directories(root + "/depth");
  std::ofstream assoc(root + "/associations.txt");
  std::ofstream gt(root + "/livingroom0.gt.freiburg");
  for (int i = 0; i < 3; ++i) {
    cv::imwrite(root + "/rgb/" + std::to_string(i) + ".png", cv::Mat(480, 640, CV_8UC3, cv::Scalar(9, 9, 9)));
    cv::imwrite(root + "/depth/" + std::to_string(i) + ".png", cv::Mat(480, 640, CV_16UC1, cv::Scalar(10000)));
    assoc << i << " depth/" << i << ".png " << i << " rgb/" << i << ".png\n";
    // The camera rises (+y in the y-up world) and yaws about y.
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d::UnitY()));
    gt << i << " 0 " << 0.5 * i << " 0 " << q.x() << " " << q.y() << " " << q.z() << " " << q.w() << "\n";
  }
  assoc.close();
  gt.close();
  auto ds = open_dataset(root);
  EXPECT_EQ(ds->format(), "icl");
  ASSERT_EQ(ds->size(), 3u);
  EXPECT_DOUBLE_EQ(ds->stamp_s(2), 2.0);
  ASSERT_TRUE(ds->default_camera().has_value());
  EXPECT_GT(ds->default_camera()->fy(), 0);  // right-handed camera
  const Trajectory t = *ds->ground_truth();
  for (const auto& p : t) EXPECT_NEAR(p.T_world_cam.linear().determinant(), 1.0, 1e-9);
  // Rising in the y-up world is moving along -y for a y-down camera frame.
  EXPECT_NEAR(t[2].T_world_cam.translation().y(), -1.0, 1e-9);
  // The reflection S R S of a yaw about y is the opposite yaw: S T S is not a plain copy.
  const Eigen::AngleAxisd aa(t[2].T_world_cam.linear());
  EXPECT_NEAR(aa.angle(), 0.2, 1e-9);
  EXPECT_NEAR(std::abs(aa.axis().y()), 1.0, 1e-9);
  EXPECT_NEAR(ds->load(0).depth_m.at<float>(1, 1), 2.0f, 1e-6);
}

TEST(Dataset, UnknownFolderExplainsWhatItLookedFor) {
  const std::string root = testing::make_temp_dir("empty");
  try {
    open_dataset(root);
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("rgb.txt"), std::string::npos);
  }
  EXPECT_THROW(open_dataset(root + "/nope"), IoError);
}

}  // namespace
}  // namespace seamesh
