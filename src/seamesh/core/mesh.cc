#include "seamesh/core/mesh.h"

#include <fmt/format.h>

#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

bool has_image(const TexturedMesh& m, size_t k) { return k < m.pages.size() && !m.pages[k].empty(); }

const EncodedPage* encoded(const TexturedMesh& m, size_t k) {
  return k < m.encoded_pages.size() && !m.encoded_pages[k].empty() ? &m.encoded_pages[k] : nullptr;
}

[[noreturn]] void missing_page(const TexturedMesh& m, size_t k) {
  throw Error(fmt::format("atlas page {} of {} is neither an image nor an encoded file", k, m.pages.size()));
}

std::vector<uchar> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot read atlas page " + path);
  return std::vector<uchar>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

bool is_jpeg(const std::vector<uchar>& b) { return b.size() > 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF; }
bool is_png(const std::vector<uchar>& b) { return b.size() > 8 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N'; }

}  // namespace

std::vector<uchar> encode_page(const cv::Mat& page, const AtlasEncoding& e) {
  std::vector<uchar> buf;
  std::vector<int> params;
  if (e.format == AtlasEncoding::Format::kJpeg) params = {cv::IMWRITE_JPEG_QUALITY, e.jpeg_quality};
  if (page.empty() || !cv::imencode(e.extension(), page, buf, params))
    throw Error(fmt::format("cannot encode an atlas page of {}x{} as {}", page.cols, page.rows, e.extension()));
  return buf;
}

cv::Mat page_image(const TexturedMesh& m, size_t k, int reduce) {
  if (reduce != 1 && reduce != 2 && reduce != 4 && reduce != 8)
    throw Error(fmt::format("page_image: reduce must be 1, 2, 4 or 8, not {}", reduce));
  if (has_image(m, k)) {
    if (reduce == 1) return m.pages[k];
    cv::Mat small;
    cv::resize(m.pages[k], small, cv::Size(m.pages[k].cols / reduce, m.pages[k].rows / reduce), 0, 0, cv::INTER_AREA);
    return small;
  }
  const EncodedPage* e = encoded(m, k);
  if (!e) missing_page(m, k);
  const int flag = reduce == 1 ? cv::IMREAD_COLOR
                   : reduce == 2 ? cv::IMREAD_REDUCED_COLOR_2
                   : reduce == 4 ? cv::IMREAD_REDUCED_COLOR_4
                                 : cv::IMREAD_REDUCED_COLOR_8;
  cv::Mat img = e->bytes ? cv::imdecode(*e->bytes, flag) : cv::imread(e->path, flag);
  if (img.empty())
    throw IoError(fmt::format("cannot decode atlas page {}{}", k, e->path.empty() ? "" : " (" + e->path + ")"));
  return img;
}

std::vector<uchar> page_file_bytes(const TexturedMesh& m, size_t k) {
  if (const EncodedPage* e = encoded(m, k)) {
    std::vector<uchar> b = e->bytes ? *e->bytes : read_bytes(e->path);
    if (m.atlas_encoding.format == AtlasEncoding::Format::kJpeg ? is_jpeg(b) : is_png(b)) return b;
  }
  if (!has_image(m, k) && !encoded(m, k)) missing_page(m, k);
  return encode_page(page_image(m, k), m.atlas_encoding);
}

void encode_pages(TexturedMesh* m) {
  m->encoded_pages.resize(m->pages.size());
  for (size_t k = 0; k < m->pages.size(); ++k) {
    if (m->pages[k].empty()) continue;
    m->encoded_pages[k].bytes = std::make_shared<const std::vector<uchar>>(encode_page(m->pages[k], m->atlas_encoding));
    m->encoded_pages[k].path.clear();
    m->pages[k] = cv::Mat();
  }
}

}  // namespace seamesh
