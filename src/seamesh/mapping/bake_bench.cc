// bake_bench: the texture bake kernel (blend_patch, one view at a time, as
// the mapper bakes) on real TUM images. Prints the median time over 15
// rounds of baking a few thousand triangle patches fresh from one frame and
// then blending a second frame into them, and of fill_gutters on the full
// page (with the page's JPEG bytes before and after the fill).
//
//   bake_bench [DATASET]
//
// DATASET defaults to ../shared/data/tum_fr1_rpy_150 (the camera of settings/tum_fr1.yaml); its
// first and tenth colour images are used.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <random>

#include "seamesh/core/camera.h"
#include "seamesh/core/camera_settings.h"
#include "seamesh/core/mesh.h"
#include "seamesh/core/settings.h"
#include "seamesh/core/stats.h"
#include "seamesh/io/dataset.h"
#include "seamesh/mapping/texture_atlas.h"

using namespace seamesh;

int main(int argc, char** argv) {
  const std::string dataset_path = argc > 1 ? argv[1] : std::string(SEAMESH_BENCH_DATA_DIR) + "/tum_fr1_rpy_150";
  try {
    const auto ds = open_dataset(dataset_path);
    if (ds->size() < 10) throw std::runtime_error(dataset_path + ": fewer than 10 frames");
    const cv::Mat a = ds->load(0).color, b = ds->load(9).color;
    const PinholeCamera cam = read_camera(Settings::load(SEAMESH_SETTINGS_DIR "/tum_fr1.yaml"));
    if (a.cols != cam.width() || a.rows != cam.height())
      throw std::runtime_error(fmt::format("{}: the images are {}x{}, the TUM fr1 camera {}x{}", dataset_path, a.cols,
                                           a.rows, cam.width(), cam.height()));
    // Triangles of 20-60 px edges (the mapper's lp_px is 60) all over the
    // image; the second view sees them a few pixels away.
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> ux(40, a.cols - 40), uy(40, a.rows - 40), ue(-30, 30);
    struct Tri {
      std::array<Eigen::Vector2d, 3> pa, pb;
      PatchRect rect;
      AtlasPacker::Slot slot;
    };
    std::vector<Tri> tris;
    AtlasPacker packer(2048);
    while (true) {
      Tri t;
      const Eigen::Vector2d c(ux(rng), uy(rng));
      for (int v = 0; v < 3; ++v) {
        t.pa[v] = c + Eigen::Vector2d(ue(rng), ue(rng));
        t.pb[v] = t.pa[v] + Eigen::Vector2d(3.2, -1.7);
      }
      t.rect = patch_rect(t.pa, 1.0, 2);
      t.slot = packer.allocate(t.rect.w, t.rect.h);
      if (t.slot.page > 0) break;  // one page full
      tris.push_back(t);
    }
    cv::Mat page(packer.page_px(), packer.page_px(), CV_8UC3, cv::Scalar::all(0));
    std::vector<double> fresh_ms, blend_ms;
    using clock = std::chrono::steady_clock;
    for (int round = 0; round < 15; ++round) {
      const auto t0 = clock::now();
      for (const Tri& t : tris)
        blend_patch({{&a, t.pa, 1.0}}, t.pa, 0.0, 2, cam, t.rect, 1.0,
                    page(cv::Rect(t.slot.x, t.slot.y, t.rect.w, t.rect.h)));
      const auto t1 = clock::now();
      for (const Tri& t : tris)
        blend_patch({{&b, t.pb, 1.0}}, t.pa, 1.0, 2, cam, t.rect, 1.0,
                    page(cv::Rect(t.slot.x, t.slot.y, t.rect.w, t.rect.h)));
      const auto t2 = clock::now();
      fresh_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      blend_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
    }
    size_t texels = 0;
    for (const Tri& t : tris) texels += static_cast<size_t>(t.rect.w) * t.rect.h;
    const double f = median(fresh_ms), bl = median(blend_ms);
    fmt::print("bake_bench: {} patches, {} box texels (one 2048 px page)\n", tris.size(), texels);
    fmt::print("  fresh patches (whole box)      median {:.2f} ms   {:.1f} ns per texel\n", f, 1e6 * f / texels);
    fmt::print("  blend into them (the band)     median {:.2f} ms\n", bl);
    std::vector<cv::Rect> boxes;
    for (const Tri& t : tris) boxes.push_back({t.slot.x, t.slot.y, t.rect.w, t.rect.h});
    std::vector<double> fill_ms;
    cv::Mat filled;
    for (int round = 0; round < 5; ++round) {
      filled = page.clone();
      const auto t0 = clock::now();
      fill_gutters(filled, boxes);
      fill_ms.push_back(std::chrono::duration<double, std::milli>(clock::now() - t0).count());
    }
    const AtlasEncoding jpeg;
    fmt::print("  fill_gutters (whole page)      median {:.2f} ms   JPEG {} bytes black, {} filled (quality {})\n",
               median(fill_ms), encode_page(page, jpeg).size(), encode_page(filled, jpeg).size(), jpeg.jpeg_quality);
  } catch (const std::exception& e) {
    std::cerr << "bake_bench: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
