#pragma once
// The textured triangle mesh exchanged between mapping (which builds it),
// render (which rasterises it) and the writers (PLY, OBJ, GLB).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace seamesh {

// How atlas pages are stored in files: JPEG (lossy, far smaller on
// photographic texture) or lossless PNG.
struct AtlasEncoding {
  enum class Format { kJpeg, kPng };
  Format format = Format::kJpeg;
  int jpeg_quality = 80;  // 1-100
  const char* extension() const { return format == Format::kJpeg ? ".jpg" : ".png"; }
  const char* mime_type() const { return format == Format::kJpeg ? "image/jpeg" : "image/png"; }
};

// An atlas page kept as its encoded file: bytes in memory, or a file on
// disk (a final page the mapper wrote out, mapping/texture_scheduler.h).
struct EncodedPage {
  std::shared_ptr<const std::vector<uchar>> bytes;  // when in memory
  std::string path;                                 // when on disk
  bool empty() const { return !bytes && path.empty(); }
};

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
  // Atlas pages, CV_8UC3 BGR. A page may be held encoded instead: then
  // pages[k] is empty and encoded_pages[k] (empty, or one per page) has it.
  // Read pages through page_image() and page_file_bytes().
  std::vector<cv::Mat> pages;
  std::vector<EncodedPage> encoded_pages;
  AtlasEncoding atlas_encoding;  // how the writers store the pages

  bool has_texture() const { return !pages.empty() && face_uvs.size() == faces.size(); }
  size_t num_vertices() const { return positions.size(); }
  size_t num_faces() const { return faces.size(); }
};

// Page k of m as an image (decoded when it is held encoded), at 1/reduce of
// its size (reduce 1, 2, 4 or 8; UVs are relative, so they still apply).
// Throws IoError when the page cannot be decoded (naming its file).
cv::Mat page_image(const TexturedMesh& m, size_t k, int reduce = 1);
// Page k as the bytes of its file in m.atlas_encoding's format: an encoded
// page as it is (when it has that format), else its image encoded now.
std::vector<uchar> page_file_bytes(const TexturedMesh& m, size_t k);
// Encodes a page image (BGR8) as `e` says; throws Error on failure.
std::vector<uchar> encode_page(const cv::Mat& page, const AtlasEncoding& e);
// Encodes every page m holds as an image, once, into encoded_pages (and
// drops the image): for a mesh that goes to several files.
void encode_pages(TexturedMesh* m);

}  // namespace seamesh
