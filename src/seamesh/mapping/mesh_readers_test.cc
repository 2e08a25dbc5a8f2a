#include "seamesh/mapping/mesh_readers.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"
#include "seamesh/mapping/mesh_writers.h"
#include "seamesh/render/rasterizer.h"

namespace seamesh {
namespace {

// A wavy 12x12 vertex grid in front of the camera, two atlas pages of noise,
// faces alternating between the pages, each with its own UVs.
TexturedMesh grid_mesh() {
  TexturedMesh m;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u01(0.f, 1.f);
  const int n = 12;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      m.positions.emplace_back(-0.6f + 1.2f * x / (n - 1), -0.5f + 1.0f * y / (n - 1),
                               2.0f + 0.1f * std::sin(0.7f * x) * std::cos(0.5f * y));
      m.colors.push_back({static_cast<uint8_t>(20 * x), static_cast<uint8_t>(20 * y), 77});
    }
  for (int y = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      const int a = y * n + x;
      m.faces.emplace_back(a, a + n, a + 1);
      m.faces.emplace_back(a + 1, a + n, a + n + 1);
    }
  for (int p = 0; p < 2; ++p) {
    cv::Mat page(128, 128, CV_8UC3);
    cv::randu(page, cv::Scalar::all(0), cv::Scalar::all(255));
    m.pages.push_back(page);
  }
  for (size_t f = 0; f < m.faces.size(); ++f) {
    m.face_page.push_back(static_cast<int>(f % 2));
    const float u0 = 0.05f + 0.8f * u01(rng), v0 = 0.05f + 0.8f * u01(rng);
    m.face_uvs.push_back({Eigen::Vector2f(u0, v0), Eigen::Vector2f(u0 + 0.1f, v0), Eigen::Vector2f(u0, v0 + 0.1f)});
  }
  m.atlas_encoding.format = AtlasEncoding::Format::kPng;  // lossless: the round trips compare texels
  return m;
}

void write_text(const std::string& path, const std::string& s) {
  std::ofstream f(path, std::ios::binary);
  f << s;
}

TEST(MeshReaders, PlyRoundTripIsExact) {
  const std::string dir = testing::make_temp_dir("ply_read");
  const TexturedMesh m = grid_mesh();
  write_ply(dir + "/mesh.ply", m);
  const TexturedMesh r = read_mesh(dir + "/mesh.ply");
  ASSERT_EQ(r.positions.size(), m.positions.size());
  ASSERT_EQ(r.colors.size(), m.colors.size());
  ASSERT_EQ(r.faces.size(), m.faces.size());
  for (size_t i = 0; i < m.positions.size(); ++i) {
    EXPECT_EQ(r.positions[i], m.positions[i]) << i;
    EXPECT_EQ(r.colors[i], m.colors[i]) << i;
  }
  for (size_t f = 0; f < m.faces.size(); ++f) EXPECT_EQ(r.faces[f], m.faces[f]) << f;
  EXPECT_FALSE(r.has_texture());
}

TEST(MeshReaders, ObjRoundTripKeepsGeometryTextureAndTheRender) {
  const std::string dir = testing::make_temp_dir("obj_read");
  const TexturedMesh m = grid_mesh();
  write_obj(dir + "/mesh.obj", m);
  const TexturedMesh r = read_mesh(dir + "/mesh.obj");
  ASSERT_EQ(r.positions.size(), m.positions.size());
  ASSERT_EQ(r.faces.size(), m.faces.size());
  ASSERT_TRUE(r.has_texture());
  ASSERT_EQ(r.pages.size(), m.pages.size());
  for (size_t p = 0; p < m.pages.size(); ++p) EXPECT_EQ(cv::norm(r.pages[p], m.pages[p], cv::NORM_INF), 0.0) << p;
  for (size_t i = 0; i < m.positions.size(); ++i) EXPECT_LT((r.positions[i] - m.positions[i]).norm(), 2e-6f) << i;
  // The writer groups faces by page: compare face by face through their vertices.
  std::map<std::array<int, 3>, size_t> index;
  for (size_t f = 0; f < m.faces.size(); ++f) index[{m.faces[f][0], m.faces[f][1], m.faces[f][2]}] = f;
  for (size_t f = 0; f < r.faces.size(); ++f) {
    const auto it = index.find({r.faces[f][0], r.faces[f][1], r.faces[f][2]});
    ASSERT_NE(it, index.end()) << "face " << f << " is not in the written mesh (winding or indices changed)";
    EXPECT_EQ(r.face_page[f], m.face_page[it->second]);
    for (int k = 0; k < 3; ++k) EXPECT_LT((r.face_uvs[f][k] - m.face_uvs[it->second][k]).norm(), 1e-6f);
  }
  // What evaluation sees: the same picture.
  const PinholeCamera cam(160, 120, 150, 150, 79.5, 59.5);
  const RenderResult a = render_mesh(m, cam, Pose::Identity()), b = render_mesh(r, cam, Pose::Identity());
  ASSERT_GT(cv::countNonZero(a.mask), 5000);  // ~90 x 75 px
  EXPECT_EQ(cv::countNonZero(a.mask != b.mask), 0);
  cv::Mat diff;
  cv::absdiff(a.color, b.color, diff);
  EXPECT_LE(cv::norm(diff, cv::NORM_INF), 2.0);
}

TEST(MeshReaders, UntexturedObjKeepsVertexColours) {
  const std::string dir = testing::make_temp_dir("obj_read_plain");
  TexturedMesh m = grid_mesh();
  m.pages.clear();
  m.face_uvs.clear();
  m.face_page.clear();
  write_obj(dir + "/plain.obj", m);
  const TexturedMesh r = read_obj(dir + "/plain.obj");
  ASSERT_EQ(r.colors.size(), m.colors.size());
  for (size_t i = 0; i < m.colors.size(); ++i)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(r.colors[i][c], m.colors[i][c], 1) << i;
  EXPECT_FALSE(r.has_texture());
  ASSERT_EQ(r.faces.size(), m.faces.size());
  for (size_t f = 0; f < m.faces.size(); ++f) EXPECT_EQ(r.faces[f], m.faces[f]);
}

TEST(MeshReaders, AsciiPlyWithAQuadAndExtraProperties) {
  const std::string dir = testing::make_temp_dir("ply_ascii");
  write_text(dir + "/q.ply",
             "ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 4\nproperty double x\nproperty double y\n"
             "property double z\nproperty float nx\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
             "element face 1\nproperty uchar flags\nproperty list uchar uint vertex_indices\nend_header\n"
             "0 0 1 9 1 2 3\n1 0 1 9 4 5 6\n1 1 1 9 7 8 9\n0 1 1 9 10 11 12\n0 4 0 1 2 3\n");
  const TexturedMesh r = read_ply(dir + "/q.ply");
  ASSERT_EQ(r.positions.size(), 4u);
  ASSERT_EQ(r.faces.size(), 2u);  // the quad as a fan
  EXPECT_EQ(r.faces[0], Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(r.faces[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_EQ(r.colors[3], (std::array<uint8_t, 3>{10, 11, 12}));
  EXPECT_EQ(r.positions[2], Eigen::Vector3f(1, 1, 1));
}

TEST(MeshReaders, BadFilesNameTheFile) {
  const std::string dir = testing::make_temp_dir("mesh_read_bad");
  const TexturedMesh m = grid_mesh();
  write_ply(dir + "/t.ply", m);
  // Truncated body.
  {
    std::ifstream f(dir + "/t.ply", std::ios::binary);
    std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    write_text(dir + "/cut.ply", s.substr(0, s.size() - 20));
  }
  const auto expect_io = [](const std::string& path, const std::string& what) {
    try {
      read_mesh(path);
      ADD_FAILURE() << path << " was read";
    } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expect_io(dir + "/cut.ply", "ends early");
  write_text(dir + "/big.ply", "ply\nformat binary_big_endian 1.0\nelement vertex 0\nend_header\n");
  expect_io(dir + "/big.ply", "binary_big_endian");
  write_text(dir + "/idx.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                               "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                               "0 0 0\n3 0 0 5\n");
  expect_io(dir + "/idx.ply", "vertex 5");
  expect_io(dir + "/missing.obj", "cannot open");
  expect_io(dir + "/mesh.stl", "unknown mesh format");
  // An OBJ whose atlas page is gone.
  write_obj(dir + "/tex.obj", m);
  std::filesystem::remove(dir + "/tex_atlas1.png");
  expect_io(dir + "/tex.obj", "tex_atlas1.png");
  write_text(dir + "/range.obj", "v 0 0 0\nv 1 0 0\nf 1 2 3\n");
  expect_io(dir + "/range.obj", "range.obj:3");
}

// Counts in the header are bounded by the file's size before anything is
// allocated, and every value cast to an int, a size or a colour is checked
// first (std::bad_alloc without a file name, and UBSan findings, before).
TEST(MeshReaders, PlyCountsAndValuesOutOfRangeNameTheFile) {
  const std::string dir = testing::make_temp_dir("ply_ranges");
  const auto expect_io = [&](const std::string& name, const std::string& text, const std::string& what) {
    const std::string path = dir + "/" + name;
    write_text(path, text);
    try {
      read_ply(path);
      ADD_FAILURE() << name << " was read";
    } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << name << ": " << e.what();
    }
  };
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  const std::string binary_vertices = "ply\nformat binary_little_endian 1.0\nelement vertex ";
  expect_io("4e9.ply", binary_vertices + "4000000000\n" + xyz + "end_header\n" + std::string(24, '\0'),
            "declares 4000000000 'vertex' elements");
  expect_io("max.ply", binary_vertices + "18446744073709551615\n" + xyz + "end_header\n",
            "declares 18446744073709551615");
  expect_io("over.ply", binary_vertices + "18446744073709551616\n" + xyz + "end_header\n", "ply:3");
  expect_io("neg.ply", binary_vertices + "-1\n" + xyz + "end_header\n", "'-1' is not a non-negative integer");
  expect_io("faces.ply", "ply\nformat ascii 1.0\nelement vertex 1\n" + xyz +
                             "element face 9999999\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n",
            "'face' elements");

  const std::string ascii = "ply\nformat ascii 1.0\nelement vertex 3\n" + xyz;
  const std::string face = "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
  expect_io("index.ply", ascii + face + "3 0 1 1e300\n", "vertex index 1e+300");
  expect_io("fcount.ply", ascii + face + "-1 0 1 2\n", "length -1");
  const std::string float_count =
      "element face 1\nproperty list float int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
  expect_io("fcount2.ply", ascii + float_count + "2.5 0 1 2\n", "length 2.5");
  expect_io("fcount3.ply", ascii + float_count + "1e30 0 1 2\n", "length 1e+30");
  expect_io("vlist.ply",
            "ply\nformat ascii 1.0\nelement vertex 1\n" + xyz +
                "property list char int extra\nend_header\n0 0 0 -1\n",
            "vertex 0 has a list 'extra' of length -1");
  expect_io("olist.ply",
            "ply\nformat ascii 1.0\nelement vertex 1\n" + xyz +
                "element other 1\nproperty list float int stuff\nend_header\n0 0 0\n1e19\n",
            "other 0 has a list 'stuff'");
  expect_io("colour.ply",
            "ply\nformat ascii 1.0\nelement vertex 1\n" + xyz +
                "property uchar red\nproperty uchar green\nproperty int blue\nend_header\n0 0 0 1 2 300\n",
            "vertex 0 has blue = 300");
  expect_io("pos.ply",
            "ply\nformat ascii 1.0\nelement vertex 1\nproperty double x\nproperty double y\nproperty double z\n"
            "end_header\n0 1e300 0\n",
            "vertex 0 has y = 1e+300");

  // An element with no properties takes no bytes, however many there are.
  write_text(dir + "/empty_elements.ply", "ply\nformat ascii 1.0\nelement nothing 18446744073709551615\n"
                                          "element vertex 1\n" + xyz + "end_header\n0 0 0\n");
  EXPECT_EQ(read_ply(dir + "/empty_elements.ply").positions.size(), 1u);
}

}  // namespace
}  // namespace seamesh
