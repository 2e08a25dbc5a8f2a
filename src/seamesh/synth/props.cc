#include "seamesh/synth/props.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"

namespace seamesh::synth {

namespace {

// Unit icosphere subdivided `levels` times (level 2: 162 vertices, 320 faces),
// faces counter-clockwise seen from outside.
void icosphere(int levels, std::vector<Eigen::Vector3d>& v, std::vector<Eigen::Vector3i>& f) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
       {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  f = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
       {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
       {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = (int)v.size() - 1;
    };
    std::vector<Eigen::Vector3i> nf;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      nf.push_back({tri[0], a, c});
      nf.push_back({tri[1], b, a});
      nf.push_back({tri[2], c, b});
      nf.push_back({a, b, c});
    }
    f.swap(nf);
  }
  for (auto& tri : f)  // make every face wind outward
    if ((v[tri[1]] - v[tri[0]]).cross(v[tri[2]] - v[tri[0]]).dot(v[tri[0]]) < 0) std::swap(tri[1], tri[2]);
}

cv::Mat rock_texture(Rng& rng) {
  const int S = 256;
  cv::Mat base(S, S, CV_32F);
  // Granite-like: two noise scales from random lattices, then speckles and cracks.
  cv::Mat g1(9, 9, CV_32F), g2(33, 33, CV_32F), fine(S, S, CV_32F);
  for (int i = 0; i < 81; ++i) g1.at<float>(i) = (float)rng.uniform(-1, 1);
  for (int i = 0; i < 33 * 33; ++i) g2.at<float>(i) = (float)rng.uniform(-1, 1);
  for (int i = 0; i < S * S; ++i) fine.at<float>(i) = (float)rng.uniform(-1, 1);
  cv::Mat n1, n2;
  cv::resize(g1, n1, cv::Size(S, S), 0, 0, cv::INTER_CUBIC);
  cv::resize(g2, n2, cv::Size(S, S), 0, 0, cv::INTER_CUBIC);
  const double grey = rng.uniform(85, 140);
  const cv::Vec3f tint(rng.uniform(0.85, 1.0), rng.uniform(0.92, 1.02), rng.uniform(0.98, 1.12));
  cv::Mat page(S, S, CV_8UC3);
  for (int y = 0; y < S; ++y)
    for (int x = 0; x < S; ++x) {
      const float b = (float)grey * (1.0f + 0.25f * n1.at<float>(y, x) + 0.15f * n2.at<float>(y, x) +
                                     0.10f * fine.at<float>(y, x));
      // Algae on part of the rock: green-brown where the coarse noise is high.
      const float algae = std::clamp((n1.at<float>(y, x) - 0.35f) * 3.0f, 0.0f, 0.8f);
      const cv::Vec3f rockc(b * tint[0], b * tint[1], b * tint[2]);
      const cv::Vec3f algc(b * 0.55f, b * 0.95f, b * 0.75f);
      const cv::Vec3f c = rockc * (1 - algae) + algc * algae;
      page.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uint8_t>(c[0]), cv::saturate_cast<uint8_t>(c[1]),
                                           cv::saturate_cast<uint8_t>(c[2]));
    }
  for (int k = 0; k < 900; ++k) {
    const double g = rng.uniform() < 0.5 ? rng.uniform(20, 55) : rng.uniform(180, 235);
    cv::circle(page, cv::Point(rng.index(S), rng.index(S)), 1 + rng.index(2), cv::Scalar(g, g, g), cv::FILLED,
               cv::LINE_AA);
  }
  for (int k = 0; k < 5; ++k) {  // cracks: dark random walks
    cv::Point p(rng.index(S), rng.index(S));
    double a = rng.uniform(0, 2 * M_PI);
    for (int s = 0; s < 12; ++s) {
      a += rng.uniform(-0.6, 0.6);
      const cv::Point q = p + cv::Point((int)(9 * std::cos(a)), (int)(9 * std::sin(a)));
      cv::line(page, p, q, cv::Scalar(28, 30, 32), 1, cv::LINE_AA);
      p = q;
    }
  }
  return page;
}

// Texture of one marker face of pw x ph texels.
cv::Mat marker_face(const SynthMarker& mk, int pw, int ph, bool top, bool printable, const cv::Scalar& ground) {
  cv::Mat page(ph, pw, CV_8UC3, ground);
  const int m = std::min(pw, ph);
  if (!printable) {  // hazard stripes on thin sides
    for (int x = -ph; x < pw; x += 24)
      cv::line(page, cv::Point(x, ph), cv::Point(x + ph, 0), cv::Scalar(20, 20, 20), 8, cv::LINE_AA);
    return page;
  }
  const int border = std::max(3, m / 22);
  cv::rectangle(page, cv::Rect(0, 0, pw, ph), cv::Scalar(15, 15, 15), 2 * border);
  // Checker corners (2x2), inside the border: strong, well-localised corners.
  const int sq = std::max(4, m / 12);
  const int off = 2 * border;
  const cv::Point corners[4] = {{off, off}, {pw - off - 2 * sq, off}, {off, ph - off - 2 * sq},
                                {pw - off - 2 * sq, ph - off - 2 * sq}};
  for (const auto& c : corners) {
    cv::rectangle(page, cv::Rect(c.x, c.y, sq, sq), cv::Scalar(15, 15, 15), cv::FILLED);
    cv::rectangle(page, cv::Rect(c.x + sq, c.y + sq, sq, sq), cv::Scalar(15, 15, 15), cv::FILLED);
  }
  const int font = cv::FONT_HERSHEY_DUPLEX;
  // Fit the label to ~68 % of the width and ~50 % of the height.
  int base = 0;
  const cv::Size unit = cv::getTextSize(mk.label, font, 1.0, 2, &base);
  double scale = std::min(0.68 * pw / unit.width, (top ? 0.46 : 0.55) * ph / unit.height);
  const int thick = std::max(2, (int)std::lround(scale * 2.6));
  const cv::Size ts = cv::getTextSize(mk.label, font, scale, thick, &base);
  const double cy = top ? 0.46 * ph : 0.5 * ph;
  cv::putText(page, mk.label, cv::Point((pw - ts.width) / 2, (int)(cy + ts.height / 2)), font, scale,
              cv::Scalar(12, 12, 12), thick, cv::LINE_AA);
  if (top && !mk.code.empty()) {
    const double s2 = scale * 0.32;
    const int t2 = std::max(1, (int)std::lround(s2 * 2.2));
    const cv::Size cs = cv::getTextSize(mk.code, font, s2, t2, &base);
    cv::putText(page, mk.code, cv::Point((pw - cs.width) / 2, (int)(0.84 * ph + cs.height / 2)), font, s2,
                cv::Scalar(12, 12, 12), t2, cv::LINE_AA);
  }
  return page;
}

std::array<uint8_t, 3> mean_rgb(const cv::Mat& page) {
  const cv::Scalar m = cv::mean(page);
  return {(uint8_t)std::lround(m[2]), (uint8_t)std::lround(m[1]), (uint8_t)std::lround(m[0])};
}

}  // namespace

TexturedMesh make_rock(const Eigen::Vector3d& base, double radius, double yaw, Rng& rng) {
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector3i> f;
  icosphere(2, v, f);
  const uint64_t s1 = rng.next(), s2 = rng.next();
  const Eigen::Vector3d scale(radius, radius * rng.uniform(0.6, 1.0), radius * rng.uniform(0.5, 0.8));
  const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  std::vector<Eigen::Vector3d> unit = v;  // undisplaced directions, for UVs
  double zmin = 1e9, zmax = -1e9;
  for (auto& p : v) {
    const double r = 1.0 + 0.22 * value_noise3(1.6 * p.x() + 7, 1.6 * p.y(), 1.6 * p.z(), s1) +
                     0.10 * value_noise3(3.7 * p.x(), 3.7 * p.y() + 3, 3.7 * p.z(), s2);
    p = (p * r).cwiseProduct(scale);
    zmin = std::min(zmin, p.z());
    zmax = std::max(zmax, p.z());
  }
  const double sink = zmin + 0.25 * (zmax - zmin);
  TexturedMesh m;
  for (const auto& p : v) m.positions.push_back((base + R * (p - Eigen::Vector3d(0, 0, sink))).cast<float>());
  m.faces = f;
  m.pages = {rock_texture(rng)};
  m.face_page.assign(f.size(), 0);
  // Planar projection along each face's dominant axis of the unit sphere:
  // consistent within a side of the rock, with seams that read as facets.
  for (const auto& tri : f) {
    const Eigen::Vector3d n = (unit[tri[1]] - unit[tri[0]]).cross(unit[tri[2]] - unit[tri[0]]);
    int k = 0;
    n.cwiseAbs().maxCoeff(&k);
    const int a = (k + 1) % 3, b = (k + 2) % 3;
    std::array<Eigen::Vector2f, 3> uv;
    for (int q = 0; q < 3; ++q)
      uv[q] = Eigen::Vector2f((float)(0.5 + 0.45 * unit[tri[q]][a]), (float)(0.5 - 0.45 * unit[tri[q]][b]));
    m.face_uvs.push_back(uv);
  }
  m.colors.assign(m.positions.size(), mean_rgb(m.pages[0]));
  return m;
}

TexturedMesh make_marker(const SynthMarker& mk, double depth_m, Rng& rng) {
  const Eigen::Vector3d ez = mk.top_normal_world.normalized();
  const Eigen::Vector3d ex = (mk.text_right_world - mk.text_right_world.dot(ez) * ez).normalized();
  const Eigen::Vector3d ey = ez.cross(ex);
  const double hx = 0.5 * mk.top_width_m, hy = 0.5 * mk.top_height_m, hz = 0.5 * depth_m;
  const Eigen::Vector3d centre = mk.top_center_world - hz * ez;
  static const cv::Scalar grounds[3] = {cv::Scalar(20, 200, 245), cv::Scalar(235, 235, 235), cv::Scalar(30, 120, 240)};
  const cv::Scalar ground = grounds[rng.index(3)];
  struct FaceDef {
    Eigen::Vector3d n, a, b;  // outward normal, image right, image up (a x b = n)
    double ha, hb;
    bool top, bottom;
  };
  const FaceDef defs[6] = {
      {ez, ex, ey, hx, hy, true, false},         {-ez, -ex, ey, hx, hy, false, true},
      {ex, ez.cross(ex), ez, hy, hz, false, false}, {-ex, ez.cross(-ex), ez, hy, hz, false, false},
      {ey, ez.cross(ey), ez, hx, hz, false, false}, {-ey, ez.cross(-ey), ez, hx, hz, false, false}};
  const double ppm = 512.0;  // texels per metre: 2 mm, text stays crisp at 1-4 m
  TexturedMesh m;
  for (const FaceDef& d : defs) {
    const double reach = std::abs(d.n.dot(ex)) * hx + std::abs(d.n.dot(ey)) * hy + std::abs(d.n.dot(ez)) * hz;
    const Eigen::Vector3d c = centre + reach * d.n;
    const int base = (int)m.positions.size();
    const Eigen::Vector3d corners[4] = {c - d.ha * d.a - d.hb * d.b, c + d.ha * d.a - d.hb * d.b,
                                        c + d.ha * d.a + d.hb * d.b, c - d.ha * d.a + d.hb * d.b};
    for (const auto& p : corners) m.positions.push_back(p.cast<float>());
    const int pw = std::max(16, (int)std::lround(2 * d.ha * ppm)), ph = std::max(16, (int)std::lround(2 * d.hb * ppm));
    const bool printable = !d.bottom && 2 * d.hb >= 0.15 && 2 * d.ha >= 0.15;
    cv::Mat page = d.bottom ? cv::Mat(ph, pw, CV_8UC3, cv::Scalar(70, 70, 70))
                            : marker_face(mk, pw, ph, d.top, printable, ground);
    const int pi = (int)m.pages.size();
    m.pages.push_back(page);
    const Eigen::Vector2f uv[4] = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
    m.faces.push_back({base, base + 1, base + 2});
    m.face_uvs.push_back({uv[0], uv[1], uv[2]});
    m.faces.push_back({base, base + 2, base + 3});
    m.face_uvs.push_back({uv[0], uv[2], uv[3]});
    m.face_page.push_back(pi);
    m.face_page.push_back(pi);
    const auto col = mean_rgb(page);
    for (int k = 0; k < 4; ++k) m.colors.push_back(col);
  }
  return m;
}

void append_mesh(TexturedMesh& dst, const TexturedMesh& src) {
  SEAMESH_CHECK(dst.faces.empty() || dst.has_texture() == src.has_texture(), "mixing textured and plain meshes");
  const int vo = (int)dst.positions.size(), po = (int)dst.pages.size();
  dst.positions.insert(dst.positions.end(), src.positions.begin(), src.positions.end());
  if (src.colors.size() == src.positions.size())
    dst.colors.insert(dst.colors.end(), src.colors.begin(), src.colors.end());
  else
    dst.colors.resize(dst.positions.size(), {128, 128, 128});
  for (const auto& f : src.faces) dst.faces.push_back(f + Eigen::Vector3i::Constant(vo));
  dst.face_uvs.insert(dst.face_uvs.end(), src.face_uvs.begin(), src.face_uvs.end());
  for (int p : src.face_page) dst.face_page.push_back(p + po);
  dst.pages.insert(dst.pages.end(), src.pages.begin(), src.pages.end());
}

}  // namespace seamesh::synth
