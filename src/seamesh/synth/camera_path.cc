#include "seamesh/synth/camera_path.h"

#include <fmt/format.h>

#include <cmath>

#include "seamesh/core/error.h"
#include "seamesh/synth/random.h"

namespace seamesh::synth {

namespace {
// Ellipticity of the loop: r(phi) = R (1 + e cos 2 phi). A perfect circle is
// a pure yaw at constant rate; the ellipse varies curvature and speed a little,
// as a real survey circuit does.
constexpr double kLoopEllipticity = 0.12;
constexpr double kTwoPi = 6.283185307179586;
// Largest yaw rate of the loop, rad/s (60 deg/s: 2 deg per frame at 30 fps).
constexpr double kMaxYawRateRadS = 60.0 * M_PI / 180.0;
}  // namespace

CameraPath::CameraPath(const SynthOptions& options, std::function<double(double, double)> ground_lowpass)
    : o_(options), ground_(std::move(ground_lowpass)) {
  length_m_ = o_.speed_mps * o_.duration_s();
  if (o_.path == "loop") {
    // A short sequence would make a tight loop with a fast spin: the radius
    // is kept at or above speed / kMaxYawRate (then the loop does not close
    // within the sequence).
    loop_radius_m_ = std::max(length_m_ / (kTwoPi * o_.loop_laps), o_.speed_mps / kMaxYawRateRadS);
  } else if (o_.path == "lawnmower") {
    const int n = o_.lawnmower_tracks;
    const double rho = 0.5 * o_.lawnmower_spacing_m;
    track_m_ = (length_m_ - (n - 1) * M_PI * rho) / n;
    if (track_m_ < 0.5)
      throw SettingsError(fmt::format(
          "Synth.path: a lawnmower of {} tracks {} m apart needs more than {:.1f} m of path, but frames / fps * "
          "speed_mps gives {:.1f} m: raise Synth.frames or Synth.speed_mps, or lower Synth.lawnmower_tracks",
          n, o_.lawnmower_spacing_m, (n - 1) * M_PI * rho + 0.5 * n, length_m_));
  }
  Rng rng(Rng::mix(o_.seed ^ 0xA5A5F00Dull));
  for (double& p : phase_) p = rng.uniform(0, kTwoPi);
}

void CameraPath::planar(double s, double& x, double& y, double& heading) const {
  if (o_.path == "loop") {
    const double R = loop_radius_m_, e = kLoopEllipticity;
    const double phi = s / R;
    const double r = R * (1 + e * std::cos(2 * phi)), dr = -2 * e * R * std::sin(2 * phi);
    x = r * std::sin(phi);
    y = R * (1 + e) - r * std::cos(phi);
    const double dx = dr * std::sin(phi) + r * std::cos(phi);
    const double dy = -dr * std::cos(phi) + r * std::sin(phi);
    heading = std::atan2(dy, dx);
    return;
  }
  if (o_.path == "line") {
    x = s;
    y = 0;
    heading = 0;
    return;
  }
  // Lawnmower: track, turn, track, ... Beyond the end the last track extends.
  const int n = o_.lawnmower_tracks;
  const double sp = o_.lawnmower_spacing_m, rho = 0.5 * sp, turn = M_PI * rho;
  double rem = std::max(0.0, s);
  for (int k = 0; k < n; ++k) {
    const bool even = k % 2 == 0;
    const bool last = k == n - 1;
    if (rem <= track_m_ || last) {
      x = even ? rem : track_m_ - rem;
      y = k * sp;
      heading = even ? 0.0 : M_PI;
      return;
    }
    rem -= track_m_;
    if (rem <= turn) {
      const double cy = k * sp + rho;
      if (even) {  // counter-clockwise around (track, cy)
        const double a = -M_PI / 2 + rem / rho;
        x = track_m_ + rho * std::cos(a);
        y = cy + rho * std::sin(a);
        heading = a + M_PI / 2;
      } else {  // clockwise around (0, cy)
        const double a = -M_PI / 2 - rem / rho;
        x = rho * std::cos(a);
        y = cy + rho * std::sin(a);
        heading = a - M_PI / 2;
      }
      return;
    }
    rem -= turn;
  }
}

Pose CameraPath::T_world_cam(double t) const {
  double x, y, heading;
  planar(o_.speed_mps * t, x, y, heading);
  auto wobble = [&](int k) {
    return 0.6 * std::sin(kTwoPi * 0.13 * t + phase_[2 * k]) + 0.4 * std::sin(kTwoPi * 0.31 * t + phase_[2 * k + 1]);
  };
  const double deg = M_PI / 180.0;
  const double roll = o_.wobble_deg * deg * wobble(0);
  const double pitch = o_.pitch_deg * deg + o_.wobble_deg * deg * wobble(1);
  const double z = ground_(x, y) + o_.altitude_m + o_.heave_m * wobble(2);

  const Eigen::Vector3d f(std::cos(heading) * std::cos(pitch), std::sin(heading) * std::cos(pitch), -std::sin(pitch));
  const Eigen::Vector3d r0(std::sin(heading), -std::cos(heading), 0.0);
  const Eigen::Vector3d d0 = f.cross(r0);
  const Eigen::Vector3d r = std::cos(roll) * r0 + std::sin(roll) * d0;
  const Eigen::Vector3d d = -std::sin(roll) * r0 + std::cos(roll) * d0;
  Pose T = Pose::Identity();
  T.linear().col(0) = r;
  T.linear().col(1) = d;
  T.linear().col(2) = f;
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

}  // namespace seamesh::synth
