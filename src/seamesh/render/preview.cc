// Preview cameras and PNG output (declared in rasterizer.h).
#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/atomic_file.h"
#include "seamesh/core/error.h"
#include "seamesh/render/rasterizer.h"

namespace seamesh {

namespace {

// The mesh's finite-vertex bounding box, its up axis and its main
// horizontal axes (see PreviewView).
struct MeshAxes {
  Eigen::Vector3d center, up, a1, a2;
  double radius = 0.0;
};

MeshAxes mesh_axes(const TexturedMesh& mesh) {
  // Bounding box and centre of the finite vertices.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  size_t n = 0;
  for (const auto& p : mesh.positions) {
    if (!p.allFinite()) continue;
    lo = lo.cwiseMin(p.cast<double>());
    hi = hi.cwiseMax(p.cast<double>());
    ++n;
  }
  if (n == 0 || mesh.faces.empty()) throw Error("cannot choose a preview camera for an empty mesh");
  const Eigen::Vector3d center = 0.5 * (lo + hi);
  double radius = 0.0;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : mesh.positions) {
    if (!p.allFinite()) continue;
    const Eigen::Vector3d d = p.cast<double>() - center;
    radius = std::max(radius, d.norm());
    cov += d * d.transpose();
  }
  radius = std::max(radius, 1e-3);
  // Up: the area-weighted face normal, which points towards the cameras that
  // made the faces. A closed mesh sums to ~0: fall back to the axis of least
  // spread, then to the camera convention's up (-y).
  Eigen::Vector3d normal_sum = Eigen::Vector3d::Zero();
  for (const auto& f : mesh.faces) {
    if ((f.array() < 0).any() || (f.array() >= (int)mesh.positions.size()).any()) continue;
    const Eigen::Vector3d a = mesh.positions[f[0]].cast<double>(), b = mesh.positions[f[1]].cast<double>(),
                          c = mesh.positions[f[2]].cast<double>();
    const Eigen::Vector3d nf = (b - a).cross(c - a);
    if (nf.allFinite()) normal_sum += nf;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Vector3d up;
  double area_sum = 0.0;
  for (const auto& f : mesh.faces) {
    if ((f.array() < 0).any() || (f.array() >= (int)mesh.positions.size()).any()) continue;
    const Eigen::Vector3d a = mesh.positions[f[0]].cast<double>(), b = mesh.positions[f[1]].cast<double>(),
                          c = mesh.positions[f[2]].cast<double>();
    const double ar = (b - a).cross(c - a).norm();
    if (std::isfinite(ar)) area_sum += ar;
  }
  if (area_sum > 0 && normal_sum.norm() > 0.2 * area_sum) {
    up = normal_sum.normalized();
  } else if (eig.eigenvalues()(1) > 1e-12) {
    up = eig.eigenvectors().col(0);  // least spread
    if (up.y() > 0) up = -up;
  } else {
    up = Eigen::Vector3d(0, -1, 0);
  }

  // Main horizontal axis: the largest-spread direction orthogonal to up.
  Eigen::Vector3d a1 = eig.eigenvectors().col(2);
  a1 -= a1.dot(up) * up;
  if (a1.norm() < 1e-6) {
    a1 = eig.eigenvectors().col(1) - eig.eigenvectors().col(1).dot(up) * up;
    if (a1.norm() < 1e-6) a1 = up.unitOrthogonal();
  }
  a1.normalize();
  // Deterministic sign: the largest component positive.
  int k = 0;
  a1.cwiseAbs().maxCoeff(&k);
  if (a1[k] < 0) a1 = -a1;
  const Eigen::Vector3d a2 = up.cross(a1);

  MeshAxes m;
  m.center = center;
  m.radius = radius;
  m.up = up;
  m.a1 = a1;
  m.a2 = a2;
  return m;
}

}  // namespace

PreviewCamera choose_preview_camera(const TexturedMesh& mesh, int width, int height, const PreviewView& view) {
  if (width <= 0 || height <= 0) throw Error(fmt::format("preview size {}x{} is not usable", width, height));
  if (!(view.hfov_deg > 1.0 && view.hfov_deg < 170.0))
    throw Error(fmt::format("PreviewView.hfov_deg must be in (1, 170) (got {})", view.hfov_deg));
  if (!(view.margin > 0.0)) throw Error(fmt::format("PreviewView.margin must be > 0 (got {})", view.margin));
  const MeshAxes m = mesh_axes(mesh);
  const Eigen::Vector3d &center = m.center, &up = m.up, &a1 = m.a1, &a2 = m.a2;
  const double radius = m.radius;

  const double az = view.azimuth_deg * M_PI / 180.0, el = view.elevation_deg * M_PI / 180.0;
  const Eigen::Vector3d dir =
      (std::cos(el) * (std::cos(az) * a1 + std::sin(az) * a2) + std::sin(el) * up).normalized();

  const double fx = 0.5 * width / std::tan(0.5 * view.hfov_deg * M_PI / 180.0);
  const double half_v = std::atan(0.5 * height / fx), half_h = 0.5 * view.hfov_deg * M_PI / 180.0;
  const double dist = radius * view.margin / std::sin(std::min(half_v, half_h));
  const Eigen::Vector3d eye = center + dist * dir;

  // Camera axes: z towards the centre; image up (-y) as close to `up` as possible.
  const Eigen::Vector3d z = -dir;
  Eigen::Vector3d x = (-up).cross(z);
  if (x.norm() < 1e-6) x = a2.cross(z);  // looking straight down the up axis
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Pose T = Pose::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = eye;
  return {PinholeCamera(width, height, fx, fx, 0.5 * (width - 1), 0.5 * (height - 1)), T};
}

PreviewCamera frame_mesh_camera(const TexturedMesh& mesh, const Eigen::Matrix3d& R_world_cam, int width, int height,
                                double hfov_deg, double margin) {
  if (width <= 0 || height <= 0) throw Error(fmt::format("preview size {}x{} is not usable", width, height));
  if (!(hfov_deg > 1.0 && hfov_deg < 170.0))
    throw Error(fmt::format("preview hfov_deg must be in (1, 170) (got {})", hfov_deg));
  if (!(margin >= 1.0)) throw Error(fmt::format("preview margin must be >= 1 (got {})", margin));
  const MeshAxes axes = mesh_axes(mesh);  // throws on an empty mesh
  const Eigen::Matrix3d R = orthonormalize(R_world_cam);
  const double fx = 0.5 * width / std::tan(0.5 * hfov_deg * M_PI / 180.0);
  // Half the image, in normalised coordinates, left for the mesh.
  const double tx = 0.5 * width / fx / margin, ty = 0.5 * height / fx / margin;
  // In the camera's axes (q = R^T p) a vertex is in view of a centre c when
  // q.z - c.z >= |q.x - c.x| / tx and the same for y. The nearest such c is
  // closed form: with A = min(q.z + q.x/tx), B = min(q.z - q.x/tx), the x
  // constraints give c.z <= A - c.x/tx and c.z <= B + c.x/tx, best at
  // c.x = tx (A - B) / 2, c.z = (A + B) / 2; likewise for y, and c.z takes the smaller.
  std::vector<Eigen::Vector3d> qs;
  for (const auto& pf : mesh.positions)
    if (pf.allFinite()) qs.push_back(R.transpose() * pf.cast<double>());
  // Stray fragments far from the rest (a few bad depths) would shrink the map
  // to a corner: only vertices within the 1st..99th percentile box, widened
  // by a tenth of its size on each side, are framed.
  Eigen::Vector3d keep_lo, keep_hi;
  for (int k = 0; k < 3; ++k) {
    std::vector<double> v(qs.size());
    for (size_t i = 0; i < qs.size(); ++i) v[i] = qs[i][k];
    std::sort(v.begin(), v.end());
    const double lo = v[v.size() / 100], hi = v[v.size() - 1 - v.size() / 100], pad = 0.1 * (hi - lo);
    keep_lo[k] = lo - pad;
    keep_hi[k] = hi + pad;
  }
  double A = INFINITY, B = INFINITY, C = INFINITY, D = INFINITY, zmin = INFINITY;
  for (const Eigen::Vector3d& q : qs) {
    if ((q.array() < keep_lo.array()).any() || (q.array() > keep_hi.array()).any()) continue;
    A = std::min(A, q.z() + q.x() / tx);
    B = std::min(B, q.z() - q.x() / tx);
    C = std::min(C, q.z() + q.y() / ty);
    D = std::min(D, q.z() - q.y() / ty);
    zmin = std::min(zmin, q.z());
  }
  Eigen::Vector3d c(tx * (A - B) / 2, ty * (C - D) / 2, std::min((A + B) / 2, (C + D) / 2));
  // Keep the nearest vertex at least a little in front (a mesh seen edge-on has no depth).
  c.z() = std::min(c.z(), zmin - 0.05 * axes.radius);
  Pose T = Pose::Identity();
  T.linear() = R;
  T.translation() = R * c;
  return {PinholeCamera(width, height, fx, fx, 0.5 * (width - 1), 0.5 * (height - 1)), T};
}

PreviewCamera preview_camera_from_above(const TexturedMesh& mesh, int width, int height, double hfov_deg,
                                        double margin) {
  const MeshAxes m = mesh_axes(mesh);
  // Looking down the up axis; image right along the longest horizontal extent.
  Eigen::Matrix3d R;
  R.col(2) = -m.up;
  R.col(0) = m.a1;
  R.col(1) = R.col(2).cross(R.col(0));
  return frame_mesh_camera(mesh, R, width, height, hfov_deg, margin);
}

Eigen::Vector3d mesh_center(const TexturedMesh& mesh) { return mesh_axes(mesh).center; }

int draw_trajectory(cv::Mat* bgr, const PreviewCamera& pc, const std::vector<Eigen::Vector3d>& centres_world,
                    const std::array<uint8_t, 3>& color_bgr) {
  SEAMESH_CHECK(bgr != nullptr && bgr->type() == CV_8UC3, "draw_trajectory needs a CV_8UC3 image");
  const Pose T_cam_world = pc.T_world_cam.inverse();
  const cv::Scalar color(color_bgr[0], color_bgr[1], color_bgr[2]);
  std::vector<cv::Point> run;
  int drawn = 0;
  auto flush = [&] {
    if (run.size() >= 2) cv::polylines(*bgr, run, false, color, 2, cv::LINE_AA);
    run.clear();
  };
  for (const auto& pw : centres_world) {
    const Eigen::Vector3d p = T_cam_world * pw;
    if (!p.allFinite() || p.z() < 1e-3) {
      flush();  // behind the preview camera: the line breaks
      continue;
    }
    const Eigen::Vector2d uv = pc.camera.project_undistorted(p);
    if (!uv.allFinite() || std::abs(uv.x()) > 1e5 || std::abs(uv.y()) > 1e5) {
      flush();
      continue;
    }
    run.emplace_back((int)std::lround(uv.x()), (int)std::lround(uv.y()));
    ++drawn;
  }
  flush();
  // The start, where the first keyframe was.
  for (const auto& pw : centres_world) {
    const Eigen::Vector3d p = T_cam_world * pw;
    if (!p.allFinite() || p.z() < 1e-3) continue;
    const Eigen::Vector2d uv = pc.camera.project_undistorted(p);
    cv::circle(*bgr, cv::Point((int)std::lround(uv.x()), (int)std::lround(uv.y())), 5, color, 2, cv::LINE_AA);
    break;
  }
  return drawn;
}

double scale_bar_length_m(double metres_per_pixel, int width_px) {
  if (!(metres_per_pixel > 0) || !std::isfinite(metres_per_pixel) || width_px <= 0) return 0.0;
  // The largest 1, 2 or 5 times a power of ten no longer than a fifth of the image.
  const double target = 0.2 * width_px * metres_per_pixel;
  const double mag = std::pow(10.0, std::floor(std::log10(target)));
  double best = mag;
  for (double m : {1.0, 2.0, 5.0})
    if (m * mag <= target * (1 + 1e-9)) best = m * mag;
  return best;
}

double draw_caption(cv::Mat* bgr, const PreviewCamera& pc, double depth_m, const std::string& caption) {
  SEAMESH_CHECK(bgr != nullptr && bgr->type() == CV_8UC3, "draw_caption needs a CV_8UC3 image");
  const int w = bgr->cols, h = bgr->rows;
  const int strip = std::max(28, h / 14);
  // A darkened strip along the bottom keeps the text readable on any texture.
  cv::Mat band = (*bgr)(cv::Rect(0, h - strip, w, strip));
  band *= 0.35;
  const double font = std::max(0.4, strip / 60.0);
  const int base = h - strip / 2 + (int)std::lround(6 * font);
  const double mpp = depth_m / pc.camera.fx();
  const double bar_m = scale_bar_length_m(mpp, w);
  if (bar_m > 0) {
    const int bar_px = (int)std::lround(bar_m / mpp);
    const int y = h - strip / 2;
    cv::line(*bgr, {10, y}, {10 + bar_px, y}, cv::Scalar(255, 255, 255), 3);
    for (int x : {10, 10 + bar_px}) cv::line(*bgr, {x, y - 6}, {x, y + 6}, cv::Scalar(255, 255, 255), 2);
    const std::string label = fmt::format("{:g} m", bar_m);
    cv::putText(*bgr, label, {16 + bar_px, base}, cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(255, 255, 255), 1,
                cv::LINE_AA);
  }
  int text_base = 0;
  const cv::Size text = cv::getTextSize(caption, cv::FONT_HERSHEY_SIMPLEX, font, 1, &text_base);
  cv::putText(*bgr, caption, {std::max(10, w - 10 - text.width), base}, cv::FONT_HERSHEY_SIMPLEX, font,
              cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
  return bar_m;
}

RenderOptions preview_render_options() {
  RenderOptions o;
  o.background_bgr = {58, 44, 36};
  o.headlight = 0.35;
  // Previews show the whole map in a few hundred pixels: quarter-size pages
  // keep their memory small on a large map.
  o.texture_reduce = 4;
  return o;
}

RenderResult render_preview(const TexturedMesh& mesh, int width, int height, const PreviewView& view,
                            const RenderOptions& options) {
  const PreviewCamera pc = choose_preview_camera(mesh, width, height, view);
  return render_mesh(mesh, pc.camera, pc.T_world_cam, options);
}

void write_png(const std::string& path, const cv::Mat& image) {
  if (image.empty()) throw IoError(fmt::format("cannot write '{}': the image is empty", path));
  const int t = image.type();
  if (t != CV_8UC1 && t != CV_8UC3 && t != CV_8UC4 && t != CV_16UC1)
    throw IoError(fmt::format("cannot write '{}': image type {} is not 8-bit 1/3/4-channel or 16-bit 1-channel",
                              path, t));
  std::vector<uchar> bytes;
  // Level 1: PNGs of synthetic sequences are written per frame, and the
  // default level 3 takes much longer for files only a little smaller.
  if (!cv::imencode(".png", image, bytes, {cv::IMWRITE_PNG_COMPRESSION, 1}))
    throw IoError(fmt::format("cannot encode '{}' as PNG", path));
  write_file_atomic(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace seamesh
