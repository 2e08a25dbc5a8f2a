#include "seamesh/synth/seabed.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "seamesh/synth/random.h"

namespace seamesh::synth {

namespace {

// Relief octaves: wavelength (m) and weight (times relief_m). The first two
// are the low-pass the vehicle follows.
constexpr double kWavelength[5] = {6.0, 3.0, 1.5, 0.75, 0.35};
constexpr double kWeight[5] = {0.55, 0.30, 0.12, 0.06, 0.03};
constexpr int kLowpassOctaves = 2;

// Smooth noise layer in [-1, 1] of W x H texels with features of about
// `wavelength_px`: a random lattice upsampled bicubically.
cv::Mat noise_layer(int W, int H, double wavelength_px, Rng& rng) {
  const int gw = std::max(2, (int)std::ceil(W / wavelength_px) + 1);
  const int gh = std::max(2, (int)std::ceil(H / wavelength_px) + 1);
  cv::Mat g(gh, gw, CV_32F);
  for (int y = 0; y < gh; ++y) {
    float* row = g.ptr<float>(y);
    for (int x = 0; x < gw; ++x) row[x] = (float)rng.uniform(-1.0, 1.0);
  }
  cv::Mat out;
  cv::resize(g, out, cv::Size(W, H), 0, 0, gw < W ? cv::INTER_CUBIC : cv::INTER_AREA);
  return out;
}

// The natural seabed's page: sand and silt patches, ripples, pebbles and
// debris, none of it repeating. `shade_tex` is the relief shading at page size.
cv::Mat natural_page(const Extent& ext, int W, int H, const cv::Mat& shade_tex, const Eigen::Vector3d& light,
                     const SynthOptions& o, Rng& rng) {
  const double w = ext.width(), d = ext.depth();
  const double px_per_m = W / w;
  const cv::Mat n_patch = noise_layer(W, H, 3.0 * px_per_m, rng);
  const cv::Mat n_big = noise_layer(W, H, 1.2 * px_per_m, rng);
  const cv::Mat n_mid = noise_layer(W, H, 0.25 * px_per_m, rng);
  const cv::Mat n_small = noise_layer(W, H, 0.05 * px_per_m, rng);
  const cv::Mat n_grain = noise_layer(W, H, 2.0, rng);
  const double ripple_angle = rng.uniform(0, M_PI);
  const double ca = std::cos(ripple_angle), sa = std::sin(ripple_angle);
  const double ripple_m = 0.14;
  const cv::Vec3f sand(128, 166, 192), silt(98, 122, 116);  // BGR
  cv::Mat page(H, W, CV_8UC3);
  for (int v = 0; v < H; ++v) {
    const float* np = n_patch.ptr<float>(v);
    const float* nb = n_big.ptr<float>(v);
    const float* nm = n_mid.ptr<float>(v);
    const float* ns = n_small.ptr<float>(v);
    const float* ng = n_grain.ptr<float>(v);
    const float* sh = shade_tex.ptr<float>(v);
    cv::Vec3b* out = page.ptr<cv::Vec3b>(v);
    const double y = ext.y1 - (v + 0.5) / px_per_m;
    for (int u = 0; u < W; ++u) {
      const double x = ext.x0 + (u + 0.5) / px_per_m;
      const float mix = std::clamp((np[u] - 0.1f) * 2.5f, 0.0f, 1.0f) * 0.7f;
      const double phase = 2 * M_PI * (x * ca + y * sa) / ripple_m + 2.5 * nb[u];
      // Ripples are asymmetric (steep lee side): a skewed sine.
      const double ripple = std::sin(phase + 0.6 * std::sin(phase));
      const float bright = (float)((1.0 + 0.10 * nb[u] + 0.09 * nm[u] + 0.08 * ns[u] + 0.07 * ng[u] +
                                    0.05 * (1 - mix) * ripple) *
                                   sh[u]);
      const cv::Vec3f c = (sand * (1 - mix) + silt * mix) * bright;
      out[u] = cv::Vec3b(cv::saturate_cast<uint8_t>(c[0]), cv::saturate_cast<uint8_t>(c[1]),
                         cv::saturate_cast<uint8_t>(c[2]));
    }
  }

  // Pebbles: shadow, stone, highlight. Most are small, a few large.
  const double area = w * d;
  const int n_pebbles = (int)(o.pebbles_per_m2 * area);
  const cv::Point2d to_light(light.x(), -light.y());  // texture v points to -y
  for (int k = 0; k < n_pebbles; ++k) {
    const double u = rng.uniform(0, W), v = rng.uniform(0, H);
    const double r_m = 0.006 + 0.03 * std::pow(rng.uniform(), 2.5);
    const double r = r_m * px_per_m;
    const double aspect = rng.uniform(0.55, 1.0);
    const double ang = rng.uniform(0, 180);
    const double g = rng.uniform(60, 215);
    const cv::Scalar stone(g * rng.uniform(0.85, 1.05), g * rng.uniform(0.9, 1.05), g * rng.uniform(0.95, 1.12));
    const cv::Size2d axes(r, r * aspect);
    auto ell = [&](cv::Point2d c, cv::Size2d ax, const cv::Scalar& col) {
      // Sub-pixel centres through cv::ellipse's fixed-point `shift`.
      const int shift = 4;
      const double s = 1 << shift;
      cv::ellipse(page, cv::Point((int)std::lround(c.x * s), (int)std::lround(c.y * s)),
                  cv::Size(std::max(1, (int)std::lround(ax.width * s)), std::max(1, (int)std::lround(ax.height * s))),
                  ang, 0, 360, col, cv::FILLED, cv::LINE_AA, shift);
    };
    ell(cv::Point2d(u, v) - 0.35 * r * to_light, axes, cv::Scalar(52, 66, 74));
    ell(cv::Point2d(u, v), axes, stone);
    if (r > 2.5) ell(cv::Point2d(u, v) + 0.3 * r * to_light, axes * 0.4, stone * 1.25);
  }
  // Shell fragments and dark debris: sharp-cornered polygons.
  const int n_debris = n_pebbles / 4;
  for (int k = 0; k < n_debris; ++k) {
    const double u = rng.uniform(0, W), v = rng.uniform(0, H);
    const double r = (0.004 + 0.014 * rng.uniform()) * px_per_m;
    const bool light_shell = rng.uniform() < 0.6;
    const double g = light_shell ? rng.uniform(205, 245) : rng.uniform(30, 60);
    const int shift = 4;
    cv::Point pts[3];
    const double a0 = rng.uniform(0, 2 * M_PI);
    for (int q = 0; q < 3; ++q) {
      const double a = a0 + q * 2.1 + rng.uniform(-0.35, 0.35);
      const double rr = r * rng.uniform(0.6, 1.2);
      pts[q] = cv::Point((int)std::lround((u + rr * std::cos(a)) * 16), (int)std::lround((v + rr * std::sin(a)) * 16));
    }
    cv::fillConvexPoly(page, pts, 3, cv::Scalar(g * 0.95, g, g * 1.02), cv::LINE_AA, shift);
  }

  return page;
}

// Smooth periodic noise in [-1, 1] on a T x T tile: white noise blurred
// with wrap-around, so the tile joins itself seamlessly.
cv::Mat periodic_noise(int T, double sigma_px, Rng& rng) {
  cv::Mat g(T, T, CV_32F);
  for (int y = 0; y < T; ++y)
    for (int x = 0; x < T; ++x) g.at<float>(y, x) = (float)rng.uniform(-1.0, 1.0);
  const int pad = std::min(T, (int)std::ceil(3 * sigma_px) + 1);
  cv::Mat big, blurred;
  cv::copyMakeBorder(g, big, pad, pad, pad, pad, cv::BORDER_WRAP);
  cv::GaussianBlur(big, blurred, cv::Size(), sigma_px);
  cv::Mat out = blurred(cv::Rect(pad, pad, T, T)).clone();
  double lo, hi;
  cv::minMaxLoc(out, &lo, &hi);
  const double scale = std::max(std::abs(lo), std::abs(hi));
  if (scale > 0) out *= 1.0 / scale;
  return out;
}

// One seamless tile of the uniform seabed, T x T texels for `tile_m` metres:
// sand with ripples that fit the tile a whole number of times, and pebbles
// drawn wrapped around its edges.
cv::Mat uniform_tile(int T, double tile_m, const SynthOptions& o, Rng& rng) {
  const double px_per_m = T / tile_m;
  const cv::Mat n_mid = periodic_noise(T, std::max(1.0, 0.04 * px_per_m), rng);
  const cv::Mat n_grain = periodic_noise(T, 1.0, rng);
  // Ripple wave numbers per tile: about 0.14 m wavelength, at an angle set by the seed.
  const int kx = std::max(1, (int)std::lround(tile_m / 0.14));
  const int ky = rng.index(2 * std::max(1, kx / 3) + 1) - std::max(1, kx / 3);
  const cv::Vec3f sand(128, 166, 192);  // BGR
  cv::Mat tile(T, T, CV_8UC3);
  for (int v = 0; v < T; ++v)
    for (int u = 0; u < T; ++u) {
      const double phase = 2 * M_PI * (kx * (u + 0.5) + ky * (v + 0.5)) / T;
      const double ripple = std::sin(phase + 0.6 * std::sin(phase));
      const float bright =
          (float)(1.0 + 0.09 * n_mid.at<float>(v, u) + 0.07 * n_grain.at<float>(v, u) + 0.06 * ripple);
      const cv::Vec3f c = sand * bright;
      tile.at<cv::Vec3b>(v, u) = cv::Vec3b(cv::saturate_cast<uint8_t>(c[0]), cv::saturate_cast<uint8_t>(c[1]),
                                           cv::saturate_cast<uint8_t>(c[2]));
    }
  const int n_pebbles = (int)std::lround(o.pebbles_per_m2 * tile_m * tile_m);
  for (int k = 0; k < n_pebbles; ++k) {
    const double u = rng.uniform(0, T), v = rng.uniform(0, T);
    const double r = (0.006 + 0.02 * std::pow(rng.uniform(), 2.5)) * px_per_m;
    const double aspect = rng.uniform(0.55, 1.0), ang = rng.uniform(0, 180), g = rng.uniform(60, 215);
    const int shift = 4;
    const double s = 1 << shift;
    const cv::Size ax(std::max(1, (int)std::lround(r * s)), std::max(1, (int)std::lround(r * aspect * s)));
    // Each copy a tile away, so a pebble crossing an edge continues on the opposite one.
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const cv::Point c((int)std::lround((u + dx * T) * s), (int)std::lround((v + dy * T) * s));
        cv::ellipse(tile, c + cv::Point((int)std::lround(0.3 * r * s), (int)std::lround(0.3 * r * s)), ax, ang, 0, 360,
                    cv::Scalar(52, 66, 74), cv::FILLED, cv::LINE_AA, shift);
        cv::ellipse(tile, c, ax, ang, 0, 360, cv::Scalar(g, g, g * 1.05), cv::FILLED, cv::LINE_AA, shift);
      }
  }
  return tile;
}

// The uniform seabed's page: uniform_tile repeated, anchored at the world
// origin, times the relief shading (as periodic as the relief).
cv::Mat uniform_page(const Extent& ext, int W, int H, const cv::Mat& shade_tex, const SynthOptions& o, Rng& rng) {
  const double px_per_m = W / ext.width(), py_per_m = H / ext.depth();
  const int T = std::max(8, (int)std::lround(o.seabed_tile_m * px_per_m));
  const cv::Mat tile = uniform_tile(T, o.seabed_tile_m, o, rng);
  auto wrap = [](double a, int n) {
    const int i = (int)std::floor(a * n);
    return ((i % n) + n) % n;
  };
  cv::Mat page(H, W, CV_8UC3);
  for (int v = 0; v < H; ++v) {
    const double y = ext.y1 - (v + 0.5) / py_per_m;
    // Tile rows run down the page, as the page's v runs to -y.
    const int tv = wrap(-y / o.seabed_tile_m, T);
    const float* sh = shade_tex.ptr<float>(v);
    cv::Vec3b* out = page.ptr<cv::Vec3b>(v);
    const cv::Vec3b* trow = tile.ptr<cv::Vec3b>(tv);
    for (int u = 0; u < W; ++u) {
      const double x = ext.x0 + (u + 0.5) / px_per_m;
      const cv::Vec3b t = trow[wrap(x / o.seabed_tile_m, T)];
      for (int c = 0; c < 3; ++c) out[u][c] = cv::saturate_cast<uint8_t>(t[c] * sh[u]);
    }
  }
  return page;
}

}  // namespace

double SeabedRelief::height(double x, double y) const {
  if (period_m_ > 0) {
    const double k = 2 * M_PI / period_m_;
    return 0.25 * relief_m_ * std::sin(k * x) * std::sin(k * y);
  }
  double h = 0;
  for (int k = 0; k < 5; ++k)
    h += kWeight[k] * value_noise2(x / kWavelength[k], y / kWavelength[k], Rng::mix(seed_ + 101 * (k + 1)));
  return relief_m_ * h;
}

double SeabedRelief::height_lowpass(double x, double y) const {
  if (period_m_ > 0) return 0.0;  // the bumps are shorter than what a vehicle follows
  double h = 0;
  for (int k = 0; k < kLowpassOctaves; ++k)
    h += kWeight[k] * value_noise2(x / kWavelength[k], y / kWavelength[k], Rng::mix(seed_ + 101 * (k + 1)));
  return relief_m_ * h;
}

void SeabedRelief::normal(double x, double y, double n[3]) const {
  const double e = 0.01;
  const double gx = (height(x + e, y) - height(x - e, y)) / (2 * e);
  const double gy = (height(x, y + e) - height(x, y - e)) / (2 * e);
  const double len = std::sqrt(gx * gx + gy * gy + 1);
  n[0] = -gx / len;
  n[1] = -gy / len;
  n[2] = 1 / len;
}

TexturedMesh build_seabed(const SeabedRelief& relief, const Extent& ext, const SynthOptions& o) {
  Rng rng(Rng::mix(o.seed ^ 0x5EABEDull));
  const double w = ext.width(), d = ext.depth();

  // --- geometry ---
  double cell = o.seabed_cell_m;
  if ((w / cell + 1) * (d / cell + 1) > 4.0e6) {
    cell = std::sqrt(w * d / 4.0e6);
    spdlog::warn("synth: seabed of {:.0f} x {:.0f} m: mesh cell enlarged to {:.3f} m", w, d, cell);
  }
  const int nx = std::max(2, (int)std::ceil(w / cell) + 1), ny = std::max(2, (int)std::ceil(d / cell) + 1);
  TexturedMesh m;
  m.positions.reserve((size_t)nx * ny);
  std::vector<float> shade((size_t)nx * ny);
  // Baked sunlight from above, slightly oblique, so the relief shows in the
  // (unlit) rendering the way ambient down-welling light shows it.
  const Eigen::Vector3d light = Eigen::Vector3d(0.4, 0.3, 1.0).normalized();
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = ext.x0 + w * i / (nx - 1), y = ext.y0 + d * j / (ny - 1);
      m.positions.emplace_back((float)x, (float)y, (float)relief.height(x, y));
      double n[3];
      relief.normal(x, y, n);
      const double s = (n[0] * light.x() + n[1] * light.y() + n[2] * light.z()) / light.z();
      shade[(size_t)j * nx + i] = (float)std::clamp(s, 0.55, 1.35);
    }
  m.faces.reserve((size_t)2 * (nx - 1) * (ny - 1));
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const int a = j * nx + i, b = a + 1, c = a + nx + 1, dd = a + nx;
      m.faces.push_back({a, b, c});
      m.faces.push_back({a, c, dd});
    }

  // --- texture ---
  double texel = o.texel_m;
  if (std::max(w, d) / texel > 8192) {
    texel = std::max(w, d) / 8192;
    spdlog::warn("synth: seabed of {:.0f} x {:.0f} m: texel enlarged to {:.4f} m", w, d, texel);
  }
  const int W = std::max(16, (int)std::ceil(w / texel)), H = std::max(16, (int)std::ceil(d / texel));
  // Relief shading: the per-vertex grid (rows = +y) flipped to texture rows (v down).
  cv::Mat shade_grid(ny, nx, CV_32F, shade.data());
  cv::Mat shade_flipped, shade_tex;
  cv::flip(shade_grid, shade_flipped, 0);
  cv::resize(shade_flipped, shade_tex, cv::Size(W, H), 0, 0, cv::INTER_LINEAR);

  const cv::Mat page = o.seabed == "uniform" ? uniform_page(ext, W, H, shade_tex, o, rng)
                                              : natural_page(ext, W, H, shade_tex, light, o, rng);

  m.pages = {page};
  m.face_page.assign(m.faces.size(), 0);
  m.face_uvs.resize(m.faces.size());
  auto uv_of = [&](int vi) {
    const Eigen::Vector3f& p = m.positions[vi];
    return Eigen::Vector2f((float)((p.x() - ext.x0) / w), (float)((ext.y1 - p.y()) / d));
  };
  for (size_t f = 0; f < m.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) m.face_uvs[f][k] = uv_of(m.faces[f][k]);
  m.colors.resize(m.positions.size());
  for (size_t i = 0; i < m.positions.size(); ++i) {
    const Eigen::Vector2f uv = uv_of((int)i);
    const int u = std::clamp((int)(uv.x() * W), 0, W - 1), v = std::clamp((int)(uv.y() * H), 0, H - 1);
    const cv::Vec3b c = page.at<cv::Vec3b>(v, u);
    m.colors[i] = {c[2], c[1], c[0]};
  }
  return m;
}

}  // namespace seamesh::synth
