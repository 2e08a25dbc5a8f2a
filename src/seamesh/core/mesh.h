#pragma once
// The textured triangle mesh exchanged between mapping (which builds it),
// render (which rasterises it) and the writers (PLY, OBJ, GLB).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

namespace seamesh {

struct TexturedMesh {
  // Vertex positions in the world frame, metres.
  std::vector<Eigen::Vector3f> positions;
  // Per-vertex colour, RGB 0-255 (for PLY and untextured rendering).
  std::vector<std::array<uint8_t, 3>> colors;
  // Triangles as vertex indices, counter-clockwise when seen from the camera
  // that made them (the normal (v1-v0)x(v2-v0) points towards that camera).
  std::vector<Eigen::Vector3i> faces;

  // Optional texture. When pages is non-empty, face_uvs and face_page have
  // one entry per face. UVs are in [0,1], u to the right and v DOWN from the
  // top row of the page (image convention, as glTF); the OBJ writer flips v.
  std::vector<std::array<Eigen::Vector2f, 3>> face_uvs;
  std::vector<int> face_page;
  std::vector<cv::Mat> pages;  // atlas pages, CV_8UC3 BGR

  bool has_texture() const { return !pages.empty() && face_uvs.size() == faces.size(); }
  size_t num_vertices() const { return positions.size(); }
  size_t num_faces() const { return faces.size(); }
};

}  // namespace seamesh
