// Preview cameras and PNG output (declared in rasterizer.h).
#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "seamesh/core/atomic_file.h"
#include "seamesh/core/error.h"
#include "seamesh/render/rasterizer.h"

namespace seamesh {

PreviewCamera choose_preview_camera(const TexturedMesh& mesh, int width, int height, const PreviewView& view) {
  if (width <= 0 || height <= 0) throw Error(fmt::format("preview size {}x{} is not usable", width, height));
  if (!(view.hfov_deg > 1.0 && view.hfov_deg < 170.0))
    throw Error(fmt::format("PreviewView.hfov_deg must be in (1, 170) (got {})", view.hfov_deg));
  if (!(view.margin > 0.0)) throw Error(fmt::format("PreviewView.margin must be > 0 (got {})", view.margin));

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
