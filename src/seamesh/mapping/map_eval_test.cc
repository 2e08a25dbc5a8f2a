#include "seamesh/mapping/map_eval.h"

#include <gtest/gtest.h>

#include <cmath>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

TEST(ParseFrameList, IndicesAndRanges) {
  EXPECT_EQ(parse_frame_list("3", 10), (std::vector<size_t>{3}));
  EXPECT_EQ(parse_frame_list("0-2,7,5-6", 10), (std::vector<size_t>{0, 1, 2, 5, 6, 7}));
  EXPECT_EQ(parse_frame_list("4-4, 2 ,1-3", 10), (std::vector<size_t>{1, 2, 3, 4}));
  EXPECT_EQ(parse_frame_list("0-9", 10).size(), 10u);
}

TEST(ParseFrameList, BadTokensAreNamed) {
  const auto message = [](const std::string& list, size_t n) {
    try {
      parse_frame_list(list, n);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("0-9,x3", 100).find("'x3'"), std::string::npos) << message("0-9,x3", 100);
  EXPECT_NE(message("9-3", 100).find("'9-3'"), std::string::npos);
  EXPECT_NE(message("9-3", 100).find("goes down"), std::string::npos);
  EXPECT_NE(message("0-100", 100).find("'0-100'"), std::string::npos);
  EXPECT_NE(message("0-100", 100).find("99"), std::string::npos);
  EXPECT_NE(message("1,,2", 100).find("empty"), std::string::npos);
  EXPECT_NE(message("", 100).find("empty"), std::string::npos);
  EXPECT_NE(message("-3", 100).find("'-3'"), std::string::npos);
  EXPECT_NE(message("1-2-3", 100).find("'1-2-3'"), std::string::npos);
  EXPECT_NE(message("0", 0).find("no frames"), std::string::npos);
}

// An equilateral face and a sliver on its edge (on the border), then the
// sliver closed in by two more faces (inside), then a degenerate face.
TEST(MeshShapeReport, BinsTheSmallestAngleAndFindsSliversOnTheBorder) {
  TexturedMesh m;
  // Equilateral (60 deg) 0-1-2; a sliver 1-3-2 on the far side of edge 1-2
  // (its apex 0.05 from the edge's midpoint: smallest angle about 5.7 deg),
  // whose edges 1-3 and 3-2 no other face has.
  const float h = std::sqrt(3.0f) / 2;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0.5f, h, 0}, {0.75f + 0.05f * h, 0.5f * h + 0.025f, 0}};
  m.faces = {{0, 1, 2}, {1, 3, 2}};
  MeshShapeReport r = mesh_shape_report(m);
  EXPECT_EQ(r.faces, 2u);
  EXPECT_EQ(r.min_angle_faces[6], 1u);  // [50, 60]
  EXPECT_EQ(r.min_angle_faces[1], 1u);  // [5, 10)
  EXPECT_EQ(r.slivers, 1u);
  EXPECT_EQ(r.border_slivers, 1u);
  EXPECT_DOUBLE_EQ(r.sliver_share(), 0.5);
  // Closed on its two open edges by two more faces (to a vertex beyond the
  // sliver's apex), the sliver lies inside: still a sliver, not on the border.
  m.positions.push_back({0.75f + 0.6f * h, 0.5f * h + 0.3f, 0});
  m.faces.push_back({1, 4, 3});
  m.faces.push_back({3, 4, 2});
  r = mesh_shape_report(m);
  EXPECT_EQ(r.faces, 4u);
  EXPECT_EQ(r.slivers, 1u);
  EXPECT_EQ(r.border_slivers, 0u);
  // A degenerate face (two vertices the same) counts as 0 degrees.
  m.faces.push_back({0, 0, 1});
  r = mesh_shape_report(m);
  EXPECT_GE(r.min_angle_faces[0], 1u);
}

}  // namespace
}  // namespace seamesh
