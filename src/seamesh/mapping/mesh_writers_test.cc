#include "seamesh/mapping/mesh_writers.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"

namespace seamesh {
namespace {

TexturedMesh two_triangles(bool textured) {
  TexturedMesh m;
  m.positions = {{0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1.5f}};
  m.colors = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {10, 20, 30}};
  m.faces = {{0, 1, 2}, {1, 3, 2}};
  if (textured) {
    m.pages = {cv::Mat(64, 64, CV_8UC3, cv::Scalar(10, 200, 30)), cv::Mat(32, 32, CV_8UC3, cv::Scalar(90, 0, 0))};
    m.face_page = {0, 1};
    m.face_uvs = {{Eigen::Vector2f(0.1f, 0.1f), Eigen::Vector2f(0.5f, 0.1f), Eigen::Vector2f(0.1f, 0.5f)},
                  {Eigen::Vector2f(0.2f, 0.2f), Eigen::Vector2f(0.7f, 0.2f), Eigen::Vector2f(0.2f, 0.9f)}};
    m.atlas_encoding.format = AtlasEncoding::Format::kPng;
  }
  return m;
}

std::string slurp(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST(MeshWriters, PlyIsBinaryWithVertexColoursAndReadsBack) {
  const std::string dir = testing::make_temp_dir("ply");
  const TexturedMesh m = two_triangles(false);
  write_ply(dir + "/m.ply", m);
  const std::string s = slurp(dir + "/m.ply");
  const size_t end = s.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  const std::string header = s.substr(0, end);
  EXPECT_NE(header.find("format binary_little_endian 1.0"), std::string::npos);
  EXPECT_NE(header.find("element vertex 4"), std::string::npos);
  EXPECT_NE(header.find("element face 2"), std::string::npos);
  EXPECT_NE(header.find("property uchar red"), std::string::npos);
  const size_t body = end + std::string("end_header\n").size();
  ASSERT_EQ(s.size(), body + 4 * 15 + 2 * 13);
  // Vertex 1 and its colour, face 1.
  float xyz[3];
  std::memcpy(xyz, s.data() + body + 15, 12);
  EXPECT_EQ(xyz[0], 1.0f);
  EXPECT_EQ(static_cast<uint8_t>(s[body + 15 + 13]), 255);  // green of vertex 1
  int32_t idx[3];
  std::memcpy(idx, s.data() + body + 60 + 13 + 1, 12);
  EXPECT_EQ(idx[0], 1);
  EXPECT_EQ(idx[1], 3);
  EXPECT_EQ(idx[2], 2);
  TexturedMesh bad = m;
  bad.faces.push_back({0, 1, 9});
  EXPECT_THROW(write_ply(dir + "/bad.ply", bad), Error);
  EXPECT_FALSE(std::filesystem::exists(dir + "/bad.ply"));
}

TEST(MeshWriters, ObjMtlAndPngPagesAreConsistent) {
  const std::string dir = testing::make_temp_dir("obj");
  const auto files = write_obj(dir + "/mesh.obj", two_triangles(true));
  EXPECT_EQ(files.size(), 4u);  // 2 pages, mtl, obj
  std::istringstream obj(slurp(dir + "/mesh.obj"));
  std::string line;
  int v = 0, vt = 0, f = 0, use = 0;
  bool mtllib = false;
  while (std::getline(obj, line)) {
    if (line.rfind("v ", 0) == 0) ++v;
    if (line.rfind("vt ", 0) == 0) ++vt;
    if (line.rfind("f ", 0) == 0) {
      ++f;
      int a, b, c, d, e, g;
      ASSERT_EQ(std::sscanf(line.c_str(), "f %d/%d %d/%d %d/%d", &a, &b, &c, &d, &e, &g), 6) << line;
      for (int i : {a, c, e}) EXPECT_TRUE(i >= 1 && i <= 4);
      for (int i : {b, d, g}) EXPECT_TRUE(i >= 1 && i <= 6);
    }
    if (line.rfind("usemtl", 0) == 0) ++use;
    if (line == "mtllib mesh.mtl") mtllib = true;
  }
  EXPECT_EQ(v, 4);
  EXPECT_EQ(vt, 6);
  EXPECT_EQ(f, 2);
  EXPECT_EQ(use, 2);
  EXPECT_TRUE(mtllib);
  // v is flipped for OBJ: 0.1 -> 0.9.
  EXPECT_NE(slurp(dir + "/mesh.obj").find("vt 0.1000000 0.9000000"), std::string::npos);
  EXPECT_NE(slurp(dir + "/mesh.mtl").find("map_Kd mesh_atlas1.png"), std::string::npos);
  const cv::Mat page = cv::imread(dir + "/mesh_atlas0.png");
  ASSERT_FALSE(page.empty());
  EXPECT_EQ(page.at<cv::Vec3b>(5, 5), cv::Vec3b(10, 200, 30));
  // Untextured: vertex colours, no mtl.
  write_obj(dir + "/plain.obj", two_triangles(false));
  EXPECT_NE(slurp(dir + "/plain.obj").find("v 1.000000 0.000000 1.000000 0.0000 1.0000 0.0000"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir + "/plain.mtl"));
}

TEST(MeshWriters, GlbLoadsBackWithTinygltf) {
  const std::string dir = testing::make_temp_dir("glb");
  GlbOptions go;
  go.trajectory_world = {{0, 0, 0}, {0.1, 0, 0}, {0.2, 0.05, 0}};
  write_glb(dir + "/scene.glb", two_triangles(true), go);
  const GlbInfo info = read_glb_info(dir + "/scene.glb");
  EXPECT_EQ(info.meshes, 2);  // map + trajectory
  EXPECT_EQ(info.images, 2);
  EXPECT_EQ(info.textures, 2);
  EXPECT_EQ(info.triangles, 2u);
  EXPECT_EQ(info.line_strip_points, 3u);
  ASSERT_EQ(info.image_sizes.size(), 2u);
  EXPECT_EQ(info.image_sizes[0][0], 64);
  EXPECT_EQ(info.image_sizes[1][1], 32);
  // Root transform diag(1, -1, -1, 1).
  EXPECT_EQ(info.root_matrix[0], 1);
  EXPECT_EQ(info.root_matrix[5], -1);
  EXPECT_EQ(info.root_matrix[10], -1);
  EXPECT_EQ(info.root_matrix[15], 1);
  // Untextured: vertex colours.
  write_glb(dir + "/plain.glb", two_triangles(false));
  const GlbInfo plain = read_glb_info(dir + "/plain.glb");
  EXPECT_EQ(plain.images, 0);
  EXPECT_EQ(plain.triangles, 2u);
  // Garbage is an IoError.
  {
    std::ofstream(dir + "/junk.glb") << "not a glb";
  }
  EXPECT_THROW(read_glb_info(dir + "/junk.glb"), IoError);
}


// JPEG pages (the default): .jpg files named by the MTL, close to the page.
TEST(MeshWriters, ObjWritesJpegPagesWhenAsked) {
  const std::string dir = testing::make_temp_dir("obj_jpeg");
  TexturedMesh m = two_triangles(true);
  m.atlas_encoding.format = AtlasEncoding::Format::kJpeg;
  const auto files = write_obj(dir + "/mesh.obj", m);
  EXPECT_EQ(files.size(), 4u);
  EXPECT_NE(slurp(dir + "/mesh.mtl").find("map_Kd mesh_atlas1.jpg"), std::string::npos);
  const std::string bytes = slurp(dir + "/mesh_atlas0.jpg");
  ASSERT_GT(bytes.size(), 3u);
  EXPECT_EQ(static_cast<unsigned char>(bytes[0]), 0xFF);
  EXPECT_EQ(static_cast<unsigned char>(bytes[1]), 0xD8);
  const cv::Mat page = cv::imread(dir + "/mesh_atlas0.jpg");
  ASSERT_EQ(page.size(), cv::Size(64, 64));
  const cv::Vec3b c = page.at<cv::Vec3b>(5, 5);
  EXPECT_NEAR(c[0], 10, 6);
  EXPECT_NEAR(c[1], 200, 6);
  EXPECT_NEAR(c[2], 30, 6);
}

// A page held encoded (a final page the mapper wrote out) is written as its
// bytes are, in the OBJ's atlas and in the GLB, and decodes for rendering.
TEST(MeshWriters, EncodedPagesAreWrittenAsTheyAre) {
  const std::string dir = testing::make_temp_dir("obj_encoded");
  TexturedMesh m = two_triangles(true);
  m.atlas_encoding.format = AtlasEncoding::Format::kJpeg;
  const std::vector<uchar> jpeg = encode_page(m.pages[1], m.atlas_encoding);
  m.encoded_pages.resize(2);
  m.encoded_pages[1].bytes = std::make_shared<const std::vector<uchar>>(jpeg);
  m.pages[1] = cv::Mat();
  write_obj(dir + "/mesh.obj", m);
  EXPECT_EQ(slurp(dir + "/mesh_atlas1.jpg"), std::string(jpeg.begin(), jpeg.end()));
  // The same page from a file on disk.
  m.encoded_pages[1] = EncodedPage{nullptr, dir + "/mesh_atlas1.jpg"};
  write_glb(dir + "/scene.glb", m);
  const GlbInfo info = read_glb_info(dir + "/scene.glb");
  ASSERT_EQ(info.images, 2);
  EXPECT_EQ(info.image_sizes[1], (std::array<int, 2>{32, 32}));
  EXPECT_EQ(page_image(m, 1).size(), cv::Size(32, 32));
  EXPECT_EQ(page_image(m, 1, 2).size(), cv::Size(16, 16));
  EXPECT_EQ(page_image(m, 0, 4).size(), cv::Size(16, 16));
  // Asked for PNG, the JPEG page is re-encoded.
  m.atlas_encoding.format = AtlasEncoding::Format::kPng;
  const std::vector<uchar> png = page_file_bytes(m, 1);
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png[1], 'P');
  // A page that is neither is an error, not an empty image.
  m.encoded_pages[1] = EncodedPage{};
  EXPECT_THROW(page_file_bytes(m, 1), Error);
  m.encoded_pages[1] = EncodedPage{nullptr, dir + "/gone.jpg"};
  try {
    page_image(m, 1);
    ADD_FAILURE() << "a missing page file was decoded";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("gone.jpg"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace seamesh
