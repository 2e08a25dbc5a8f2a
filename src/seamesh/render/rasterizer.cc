#include "seamesh/render/rasterizer.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "seamesh/core/error.h"

namespace seamesh {

void RenderOptions::check() const {
  if (!(near_m > 0.0) || !std::isfinite(near_m))
    throw Error(fmt::format("RenderOptions.near_m must be > 0 (got {})", near_m));
  if (!(far_m > near_m)) throw Error(fmt::format("RenderOptions.far_m ({}) must exceed near_m ({})", far_m, near_m));
  if (!(headlight >= 0.0 && headlight <= 1.0))
    throw Error(fmt::format("RenderOptions.headlight must be in [0, 1] (got {})", headlight));
  if (texture_reduce != 1 && texture_reduce != 2 && texture_reduce != 4 && texture_reduce != 8)
    throw Error(fmt::format("RenderOptions.texture_reduce must be 1, 2, 4 or 8 (got {})", texture_reduce));
}

namespace {

// A vertex of a (possibly clipped) triangle in the camera frame, with its
// barycentric coordinates with respect to the ORIGINAL face, so the z-buffer
// always stores attributes of the mesh's face, whatever the clipping did.
struct ClipVertex {
  Eigen::Vector3f p;
  Eigen::Vector3f bary;
};

// One pixel of the visibility buffer.
struct Fragment {
  float inv_z;  // 1 / depth; 0 = empty (infinitely far)
  int face;
  float b1, b2;  // perspective-correct barycentrics of vertices 1 and 2
};

struct ScreenVertex {
  double x, y;    // pixel coordinates
  double inv_z;   // 1 / z
  Eigen::Vector3f bary_over_z;  // original-face barycentrics / z, for perspective correction
};

}  // namespace

struct MeshRenderer::Impl {
  RenderOptions options;
  std::vector<Eigen::Vector3f> positions;
  std::vector<std::array<uint8_t, 3>> colors;  // RGB
  std::vector<Eigen::Vector3i> faces;
  std::vector<Eigen::Vector3f> normals_world;  // unit, zero for degenerate faces
  bool textured = false;
  std::vector<std::array<Eigen::Vector2f, 3>> face_uvs;
  std::vector<int> face_page;
  std::vector<std::vector<cv::Mat>> pyramids;  // per page, level 0 = the page
  // log2 of the surface area of one level-0 texel of each face, m^2; -inf when
  // the face has no usable UV area (then level 0 is always used).
  std::vector<float> log2_texel_m2;

  void rasterize_triangle(const ScreenVertex* v, int face, int width, int height, float inv_far,
                          std::vector<Fragment>& buf) const;
  cv::Vec3f sample(int page, float u, float v, float lod) const;
};

MeshRenderer::MeshRenderer(const TexturedMesh& mesh, const RenderOptions& options)
    : impl_(std::make_unique<Impl>()) {
  options.check();
  Impl& m = *impl_;
  m.options = options;
  m.positions = mesh.positions;
  m.faces = mesh.faces;
  const int nv = (int)mesh.positions.size();
  if (!mesh.colors.empty() && (int)mesh.colors.size() != nv)
    throw Error(fmt::format("mesh has {} colours for {} vertices", mesh.colors.size(), nv));
  m.colors = mesh.colors;
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const Eigen::Vector3i& t = mesh.faces[f];
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || t[k] >= nv)
        throw Error(fmt::format("mesh face {} refers to vertex {} of {}", f, t[k], nv));
  }
  m.normals_world.resize(m.faces.size());
  for (size_t f = 0; f < m.faces.size(); ++f) {
    const Eigen::Vector3i& t = m.faces[f];
    Eigen::Vector3f n = (m.positions[t[1]] - m.positions[t[0]]).cross(m.positions[t[2]] - m.positions[t[0]]);
    const float len = n.norm();
    m.normals_world[f] = len > 0 && std::isfinite(len) ? Eigen::Vector3f(n / len) : Eigen::Vector3f::Zero();
  }

  const bool want_texture = options.color_source == RenderOptions::ColorSource::kAuto ||
                            options.color_source == RenderOptions::ColorSource::kTexture;
  if (!mesh.pages.empty()) {
    if (mesh.face_uvs.size() != mesh.faces.size() || mesh.face_page.size() != mesh.faces.size())
      throw Error(fmt::format("textured mesh has {} faces but {} face_uvs and {} face_page entries",
                              mesh.faces.size(), mesh.face_uvs.size(), mesh.face_page.size()));
    for (size_t p = 0; p < mesh.pages.size(); ++p)
      if (mesh.pages[p].empty() ? p >= mesh.encoded_pages.size() || mesh.encoded_pages[p].empty()
                                : mesh.pages[p].type() != CV_8UC3)
        throw Error(fmt::format("texture page {} is empty or not CV_8UC3", p));
    for (size_t f = 0; f < mesh.faces.size(); ++f)
      if (mesh.face_page[f] < 0 || mesh.face_page[f] >= (int)mesh.pages.size())
        throw Error(fmt::format("mesh face {} uses texture page {} of {}", f, mesh.face_page[f], mesh.pages.size()));
  }
  if (want_texture && mesh.has_texture()) {
    m.textured = true;
    m.face_uvs = mesh.face_uvs;
    m.face_page = mesh.face_page;
    m.pyramids.resize(mesh.pages.size());
    for (size_t p = 0; p < mesh.pages.size(); ++p) {
      m.pyramids[p].push_back(page_image(mesh, p, options.texture_reduce));
      if (!options.mipmaps) continue;
      while (std::min(m.pyramids[p].back().cols, m.pyramids[p].back().rows) > 8) {
        cv::Mat down;
        cv::pyrDown(m.pyramids[p].back(), down);
        m.pyramids[p].push_back(down);
      }
    }
    m.log2_texel_m2.resize(m.faces.size());
    for (size_t f = 0; f < m.faces.size(); ++f) {
      const Eigen::Vector3i& t = m.faces[f];
      const double area3 =
          0.5 * (m.positions[t[1]] - m.positions[t[0]]).cross(m.positions[t[2]] - m.positions[t[0]]).norm();
      const auto& uv = m.face_uvs[f];
      const cv::Mat& page = m.pyramids[m.face_page[f]].front();
      const Eigen::Vector2f e1 = uv[1] - uv[0], e2 = uv[2] - uv[0];
      const double area_texels = 0.5 * std::abs((double)e1.x() * e2.y() - (double)e1.y() * e2.x()) * page.cols * page.rows;
      m.log2_texel_m2[f] = area_texels > 1e-9 && area3 > 0 ? (float)std::log2(area3 / area_texels)
                                                            : -std::numeric_limits<float>::infinity();
    }
  }
}

MeshRenderer::~MeshRenderer() = default;
MeshRenderer::MeshRenderer(MeshRenderer&&) noexcept = default;
MeshRenderer& MeshRenderer::operator=(MeshRenderer&&) noexcept = default;
const RenderOptions& MeshRenderer::options() const { return impl_->options; }

// Rasterises one triangle (after near clipping, all z >= near) into the
// visibility buffer. Edge functions are evaluated in double so that the
// top-left rule is exact for vertices on the pixel grid.
void MeshRenderer::Impl::rasterize_triangle(const ScreenVertex* in, int face, int width, int height, float inv_far,
                                             std::vector<Fragment>& buf) const {
  const ScreenVertex* v[3] = {&in[0], &in[1], &in[2]};
  double area2 = (v[1]->x - v[0]->x) * (v[2]->y - v[0]->y) - (v[2]->x - v[0]->x) * (v[1]->y - v[0]->y);
  if (!(std::abs(area2) > 0.0) || !std::isfinite(area2)) return;  // degenerate on screen
  if (area2 < 0) {
    std::swap(v[1], v[2]);
    area2 = -area2;
  }
  const double min_x = std::min({v[0]->x, v[1]->x, v[2]->x});
  const double max_x = std::max({v[0]->x, v[1]->x, v[2]->x});
  const double min_y = std::min({v[0]->y, v[1]->y, v[2]->y});
  const double max_y = std::max({v[0]->y, v[1]->y, v[2]->y});
  const int x0 = std::max(0, (int)std::ceil(std::max(min_x, -1.0)));
  const int x1 = std::min(width - 1, (int)std::floor(std::min(max_x, (double)width)));
  const int y0 = std::max(0, (int)std::ceil(std::max(min_y, -1.0)));
  const int y1 = std::min(height - 1, (int)std::floor(std::min(max_y, (double)height)));
  if (x0 > x1 || y0 > y1) return;

  // Edge i is opposite vertex i: E_i(p) = (b - a) x (p - a) with (a, b) =
  // (v[i+1], v[i+2]); E_i / area2 is the screen-space barycentric of v[i].
  double A[3], B[3], C[3];
  bool inclusive[3];
  for (int i = 0; i < 3; ++i) {
    // The coefficients are computed from the endpoints in a canonical order
    // and negated for the other direction, so the two triangles sharing an
    // edge get exactly opposite values at every pixel (FP negation is exact)
    // and the top-left tie rule below is consistent.
    const ScreenVertex* a = v[(i + 1) % 3];
    const ScreenVertex* b = v[(i + 2) % 3];
    const bool flip = b->x < a->x || (b->x == a->x && b->y < a->y);
    if (flip) std::swap(a, b);
    const double dx = b->x - a->x, dy = b->y - a->y;
    // E(p) = dx * (py - ay) - dy * (px - ax) = A px + B py + C
    const double s = flip ? -1.0 : 1.0;
    A[i] = -dy * s;
    B[i] = dx * s;
    C[i] = (dy * a->x - dx * a->y) * s;
    // Top-left rule: an edge shared by two triangles is traversed in opposite
    // directions by them, and exactly one direction satisfies this test.
    const double ddx = dx * s, ddy = dy * s;
    inclusive[i] = ddy > 0 || (ddy == 0 && ddx < 0);
  }
  const double inv_area = 1.0 / area2;
  const double iz0 = v[0]->inv_z, iz1 = v[1]->inv_z, iz2 = v[2]->inv_z;
  const Eigen::Vector3f& q0 = v[0]->bary_over_z;
  const Eigen::Vector3f& q1 = v[1]->bary_over_z;
  const Eigen::Vector3f& q2 = v[2]->bary_over_z;

  for (int y = y0; y <= y1; ++y) {
    // Span of x where every edge function is >= 0 on this row, widened by a
    // pixel; the exact per-pixel test below decides the boundary pixels.
    double lo = x0, hi = x1;
    for (int i = 0; i < 3; ++i) {
      const double r = B[i] * y + C[i];
      if (A[i] > 0) {
        lo = std::max(lo, std::floor(-r / A[i]) - 1.0);
      } else if (A[i] < 0) {
        hi = std::min(hi, std::ceil(-r / A[i]) + 1.0);
      } else if (r < 0 || (r == 0 && !inclusive[i])) {
        lo = 1.0;
        hi = 0.0;  // empty row
      }
    }
    if (lo > hi) continue;
    const int xs = (int)lo, xe = (int)hi;
    // Evaluated directly (not incrementally) for the exactness argued above.
    const double r0 = B[0] * y + C[0], r1 = B[1] * y + C[1], r2 = B[2] * y + C[2];
    Fragment* row = buf.data() + (size_t)y * width;
    for (int x = xs; x <= xe; ++x) {
      const double e0 = A[0] * x + r0, e1 = A[1] * x + r1, e2 = A[2] * x + r2;
      if (e0 < 0 || e1 < 0 || e2 < 0) continue;
      if ((e0 == 0 && !inclusive[0]) || (e1 == 0 && !inclusive[1]) || (e2 == 0 && !inclusive[2])) continue;
      const double l0 = e0 * inv_area, l1 = e1 * inv_area, l2 = e2 * inv_area;
      const float inv_z = (float)(l0 * iz0 + l1 * iz1 + l2 * iz2);
      Fragment& frag = row[x];
      if (!(inv_z > frag.inv_z) || inv_z < inv_far) continue;
      frag.inv_z = inv_z;
      frag.face = face;
      const float z = 1.0f / inv_z;
      frag.b1 = (float)(l0 * q0[1] + l1 * q1[1] + l2 * q2[1]) * z;
      frag.b2 = (float)(l0 * q0[2] + l1 * q1[2] + l2 * q2[2]) * z;
    }
  }
}

namespace {

// Bilinear (or nearest) lookup in one level, clamp-to-edge. (u, v) in [0,1]
// with (0,0) the top-left corner of the top-left texel. Bilinear weights in
// 8-bit fixed point: exact to 1/256, and integer arithmetic on the shading
// path that dominates a textured render.
inline cv::Vec3f sample_level(const cv::Mat& img, float u, float v, bool bilinear) {
  const float fx = u * img.cols - 0.5f, fy = v * img.rows - 0.5f;
  if (!bilinear) {
    const int x = std::clamp((int)std::lround(fx), 0, img.cols - 1);
    const int y = std::clamp((int)std::lround(fy), 0, img.rows - 1);
    const cv::Vec3b& c = img.at<cv::Vec3b>(y, x);
    return {(float)c[0], (float)c[1], (float)c[2]};
  }
  // Clamp before the integer conversion so that wild UVs cannot overflow.
  const float cfx = std::clamp(fx, -1.0f, (float)img.cols), cfy = std::clamp(fy, -1.0f, (float)img.rows);
  const int ix = (int)std::floor(cfx), iy = (int)std::floor(cfy);
  const int wx = (int)((cfx - ix) * 256.0f), wy = (int)((cfy - iy) * 256.0f);
  const int xa = std::clamp(ix, 0, img.cols - 1), xb = std::clamp(ix + 1, 0, img.cols - 1);
  const int ya = std::clamp(iy, 0, img.rows - 1), yb = std::clamp(iy + 1, 0, img.rows - 1);
  const uint8_t* ra = img.ptr<uint8_t>(ya);
  const uint8_t* rb = img.ptr<uint8_t>(yb);
  const uint8_t *p00 = ra + 3 * xa, *p01 = ra + 3 * xb, *p10 = rb + 3 * xa, *p11 = rb + 3 * xb;
  const int w00 = (256 - wx) * (256 - wy), w01 = wx * (256 - wy), w10 = (256 - wx) * wy, w11 = wx * wy;
  constexpr float kNorm = 1.0f / 65536.0f;
  return {(float)(p00[0] * w00 + p01[0] * w01 + p10[0] * w10 + p11[0] * w11) * kNorm,
          (float)(p00[1] * w00 + p01[1] * w01 + p10[1] * w10 + p11[1] * w11) * kNorm,
          (float)(p00[2] * w00 + p01[2] * w01 + p10[2] * w10 + p11[2] * w11) * kNorm};
}

// log2 to about 0.01: exponent bits plus a quadratic in the mantissa. Only
// used to pick a mip level.
inline float fast_log2(float x) {
  uint32_t bits;
  std::memcpy(&bits, &x, 4);
  const float e = (float)((int)((bits >> 23) & 255) - 127);
  bits = (bits & 0x007FFFFFu) | 0x3F800000u;
  float m;
  std::memcpy(&m, &bits, 4);  // mantissa in [1, 2)
  return e + (-0.34484843f * m + 2.02466578f) * m - 0.67487759f;
}

}  // namespace

cv::Vec3f MeshRenderer::Impl::sample(int page, float u, float v, float lod) const {
  const std::vector<cv::Mat>& pyr = pyramids[page];
  if (!(lod > 0.1f) || pyr.size() == 1) return sample_level(pyr[0], u, v, options.bilinear);
  const float max_level = (float)(pyr.size() - 1);
  if (lod >= max_level) return sample_level(pyr.back(), u, v, options.bilinear);
  int l = (int)lod;
  float t = lod - l;
  // Near a level, one lookup instead of two (the blend weight is < 10 %).
  if (t < 0.1f) return sample_level(pyr[l], u, v, options.bilinear);
  if (t > 0.9f) return sample_level(pyr[l + 1], u, v, options.bilinear);
  const cv::Vec3f a = sample_level(pyr[l], u, v, options.bilinear);
  const cv::Vec3f b = sample_level(pyr[l + 1], u, v, options.bilinear);
  return a + t * (b - a);
}

RenderResult MeshRenderer::render(const PinholeCamera& camera, const Pose& T_world_cam) const {
  return render(camera, T_world_cam, RollingShutter{});
}

RenderResult MeshRenderer::render(const PinholeCamera& camera, const Pose& T_world_cam,
                                  const RollingShutter& rolling_shutter) const {
  const Impl& m = *impl_;
  const int W = camera.width(), H = camera.height();
  if (W <= 0 || H <= 0) throw Error(fmt::format("render: camera size {}x{} is not usable", W, H));
  const double fx = camera.fx(), fy = camera.fy(), cx = camera.cx(), cy = camera.cy();
  const float near = (float)m.options.near_m;
  const float inv_far = (float)(1.0 / m.options.far_m);

  const Pose T_cam_world = T_world_cam.inverse();
  const Eigen::Matrix3f R = T_cam_world.linear().cast<float>();
  const Eigen::Vector3f t = T_cam_world.translation().cast<float>();

  std::vector<Eigen::Vector3f> pc(m.positions.size());
  if (!rolling_shutter.active()) {
    for (size_t i = 0; i < m.positions.size(); ++i) pc[i] = R * m.positions[i] + t;
  } else {
    // Each vertex as seen by the row that sees it; the triangles between are
    // drawn linearly (a mapped triangle spans a few rows, a small fraction
    // of the readout).
    const double fyd = camera.fy(), cyd = camera.cy();
    const auto row_of = [fyd, cyd](const Eigen::Vector3d& p) { return fyd * p.y() / p.z() + cyd; };
    for (size_t i = 0; i < m.positions.size(); ++i) {
      const Eigen::Vector3d p = (R * m.positions[i] + t).cast<double>();
      pc[i] = to_row_camera(rolling_shutter, p, row_of).cast<float>();
    }
  }

  std::vector<Fragment> buf((size_t)W * H, Fragment{0.0f, -1, 0.0f, 0.0f});
  RenderResult result;

  // Frustum side planes with a margin, to drop off-screen triangles before
  // setup: a triangle is skipped when all its vertices are outside one plane.
  const double margin = 2.0;
  const float kx_lo = (float)((-margin - cx) / fx), kx_hi = (float)((W - 1 + margin - cx) / fx);
  const float ky_lo = (float)((-margin - cy) / fy), ky_hi = (float)((H - 1 + margin - cy) / fy);

  auto project = [&](const Eigen::Vector3f& p, const Eigen::Vector3f& bary) {
    ScreenVertex s;
    const double iz = 1.0 / p.z();
    s.x = fx * p.x() * iz + cx;
    s.y = fy * p.y() * iz + cy;
    s.inv_z = iz;
    s.bary_over_z = bary * (float)iz;
    return s;
  };

  const Eigen::Vector3f e0(1, 0, 0), e1(0, 1, 0), e2(0, 0, 1);
  for (size_t f = 0; f < m.faces.size(); ++f) {
    const Eigen::Vector3i& tri = m.faces[f];
    const Eigen::Vector3f& a = pc[tri[0]];
    const Eigen::Vector3f& b = pc[tri[1]];
    const Eigen::Vector3f& c = pc[tri[2]];
    if (a.z() < near && b.z() < near && c.z() < near) continue;
    if (a.z() > m.options.far_m && b.z() > m.options.far_m && c.z() > m.options.far_m) continue;
    if ((a.x() < kx_lo * a.z() && b.x() < kx_lo * b.z() && c.x() < kx_lo * c.z()) ||
        (a.x() > kx_hi * a.z() && b.x() > kx_hi * b.z() && c.x() > kx_hi * c.z()) ||
        (a.y() < ky_lo * a.z() && b.y() < ky_lo * b.z() && c.y() < ky_lo * c.z()) ||
        (a.y() > ky_hi * a.z() && b.y() > ky_hi * b.z() && c.y() > ky_hi * c.z()))
      continue;
    if (!a.allFinite() || !b.allFinite() || !c.allFinite()) continue;
    if (m.options.cull_backfaces) {
      // Facing away when the normal points away from the camera centre.
      const Eigen::Vector3f n = (b - a).cross(c - a);
      if (n.dot(a) >= 0) continue;
    }
    if (a.z() >= near && b.z() >= near && c.z() >= near) {
      const ScreenVertex sv[3] = {project(a, e0), project(b, e1), project(c, e2)};
      m.rasterize_triangle(sv, (int)f, W, H, inv_far, buf);
      ++result.triangles_drawn;
      continue;
    }
    // Sutherland-Hodgman against z = near: at most 4 vertices remain.
    const ClipVertex in[3] = {{a, e0}, {b, e1}, {c, e2}};
    ClipVertex out[4];
    int n_out = 0;
    for (int i = 0; i < 3; ++i) {
      const ClipVertex& p = in[i];
      const ClipVertex& q = in[(i + 1) % 3];
      const bool p_in = p.p.z() >= near, q_in = q.p.z() >= near;
      if (p_in) out[n_out++] = p;
      if (p_in != q_in) {
        const float s = (near - p.p.z()) / (q.p.z() - p.p.z());
        ClipVertex r{p.p + s * (q.p - p.p), p.bary + s * (q.bary - p.bary)};
        r.p.z() = near;
        out[n_out++] = r;
      }
    }
    for (int k = 1; k + 1 < n_out; ++k) {
      const ScreenVertex sv[3] = {project(out[0].p, out[0].bary), project(out[k].p, out[k].bary),
                                  project(out[k + 1].p, out[k + 1].bary)};
      m.rasterize_triangle(sv, (int)f, W, H, inv_far, buf);
      ++result.triangles_drawn;
    }
  }

  // Resolve: depth, mask, face id, then shade every covered pixel once.
  result.depth_m.create(H, W, CV_32F);
  result.mask.create(H, W, CV_8U);
  result.face_id.create(H, W, CV_32S);
  const auto src = m.options.color_source;
  const bool want_color = src != RenderOptions::ColorSource::kNone;
  if (want_color)
    result.color = cv::Mat(H, W, CV_8UC3,
                           cv::Scalar(m.options.background_bgr[0], m.options.background_bgr[1], m.options.background_bgr[2]));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float headlight = (float)m.options.headlight;
  const float log2_fxfy = (float)std::log2(fx * fy);
  for (int y = 0; y < H; ++y) {
    const Fragment* row = buf.data() + (size_t)y * W;
    float* drow = result.depth_m.ptr<float>(y);
    uint8_t* mrow = result.mask.ptr<uint8_t>(y);
    int32_t* frow = result.face_id.ptr<int32_t>(y);
    cv::Vec3b* crow = want_color ? result.color.ptr<cv::Vec3b>(y) : nullptr;
    for (int x = 0; x < W; ++x) {
      const Fragment& fr = row[x];
      if (fr.face < 0) {
        drow[x] = nan;
        mrow[x] = 0;
        frow[x] = -1;
        continue;
      }
      const float z = 1.0f / fr.inv_z;
      drow[x] = z;
      mrow[x] = 255;
      frow[x] = fr.face;
      if (!want_color) continue;
      const float b1 = fr.b1, b2 = fr.b2, b0 = 1.0f - b1 - b2;
      const Eigen::Vector3i& tri = m.faces[fr.face];
      cv::Vec3f bgr;
      // |n . d| with d = ((u-cx)/fx, (v-cy)/fy, 1): the surface area one pixel
      // covers is z^2 / (fx fy |n . d|); it sets the mip level and the headlight.
      float n_dot_d = 1.0f;
      const bool need_n = headlight > 0 || m.textured;
      if (need_n) {
        const Eigen::Vector3f n = R * m.normals_world[fr.face];
        const Eigen::Vector3f d((float)((x - cx) / fx), (float)((y - cy) / fy), 1.0f);
        n_dot_d = std::max(std::abs(n.dot(d)), 1e-4f);
      }
      if (m.textured) {
        const auto& uv = m.face_uvs[fr.face];
        const float u = b0 * uv[0].x() + b1 * uv[1].x() + b2 * uv[2].x();
        const float v = b0 * uv[0].y() + b1 * uv[1].y() + b2 * uv[2].y();
        float lod = 0.0f;
        if (m.options.mipmaps) {
          const float log2_pixel_m2 = fast_log2(z * z / n_dot_d) - log2_fxfy;
          lod = 0.5f * (log2_pixel_m2 - m.log2_texel_m2[fr.face]);
        }
        bgr = m.sample(m.face_page[fr.face], u, v, lod);
      } else if (!m.colors.empty()) {
        const auto& c0 = m.colors[tri[0]];
        const auto& c1 = m.colors[tri[1]];
        const auto& c2 = m.colors[tri[2]];
        for (int k = 0; k < 3; ++k)  // colours are RGB, output BGR
          bgr[2 - k] = b0 * c0[k] + b1 * c1[k] + b2 * c2[k];
      } else {
        bgr = cv::Vec3f(180, 180, 180);
      }
      if (headlight > 0) {
        const float cosang = n_dot_d / std::sqrt(((x - cx) / fx) * ((x - cx) / fx) + ((y - cy) / fy) * ((y - cy) / fy) + 1.0);
        bgr *= (1.0f - headlight) + headlight * std::min(cosang, 1.0f);
      }
      crow[x] = cv::Vec3b(cv::saturate_cast<uint8_t>(bgr[0]), cv::saturate_cast<uint8_t>(bgr[1]),
                          cv::saturate_cast<uint8_t>(bgr[2]));
    }
  }
  return result;
}

RenderResult render_mesh(const TexturedMesh& mesh, const PinholeCamera& camera, const Pose& T_world_cam,
                         const RenderOptions& options) {
  return MeshRenderer(mesh, options).render(camera, T_world_cam);
}

}  // namespace seamesh
