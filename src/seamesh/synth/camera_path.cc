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
  } else if (o_.path == "lawnmower" || o_.path == "survey") {
    tracks_ = tracks(o_);
    const size_t n = tracks_.y.size();
    double turns_m = 0;
    for (size_t k = 0; k + 1 < n; ++k) turns_m += M_PI * 0.5 * std::abs(tracks_.y[k + 1] - tracks_.y[k]);
    track_m_ = (length_m_ - turns_m) / static_cast<double>(n);
    if (track_m_ < 0.5)
      throw SettingsError(fmt::format(
          "Synth.path: a {} of {} tracks {} m apart needs more than {:.1f} m of path, but frames / fps * "
          "speed_mps gives {:.1f} m: raise Synth.frames or Synth.speed_mps, or lower Synth.lawnmower_tracks{}",
          o_.path, n, o_.lawnmower_spacing_m, turns_m + 0.5 * static_cast<double>(n), length_m_,
          o_.path == "survey" ? " or Synth.survey_passes" : ""));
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
  // Lawnmower and survey: track, turn, track, ... Beyond the end the last
  // track extends.
  const size_t n = tracks_.y.size();
  double rem = std::max(0.0, s);
  for (size_t k = 0; k < n; ++k) {
    const bool even = k % 2 == 0;  // flown along +x
    if (rem <= track_m_ || k + 1 == n) {
      x = even ? rem : track_m_ - rem;
      y = tracks_.y[k];
      heading = even ? 0.0 : M_PI;
      return;
    }
    rem -= track_m_;
    const double dy = tracks_.y[k + 1] - tracks_.y[k];
    const double rho = 0.5 * std::abs(dy), turn = M_PI * rho;
    if (rem <= turn) {
      // Counter-clockwise when the track along +x turns to +y, or the track
      // along -x to -y; the angle a is that of the vehicle seen from the centre.
      const double sigma = even == (dy > 0) ? 1.0 : -1.0;
      const double heading0 = even ? 0.0 : M_PI;
      const double a0 = heading0 - sigma * M_PI / 2;
      const double cx = (even ? track_m_ : 0.0) - rho * std::cos(a0);
      const double cy = tracks_.y[k] - rho * std::sin(a0);
      const double a = a0 + sigma * rem / rho;
      x = cx + rho * std::cos(a);
      y = cy + rho * std::sin(a);
      heading = a + sigma * M_PI / 2;
      return;
    }
    rem -= turn;
  }
}

CameraPath::Tracks CameraPath::tracks(const SynthOptions& o) {
  Tracks t;
  const int n = o.lawnmower_tracks;
  const double sp = o.lawnmower_spacing_m;
  const int passes = o.path == "survey" ? o.survey_passes : 1;
  for (int p = 0; p < passes; ++p) {
    if (p % 2 == 0) {
      for (int k = 0; k < n; ++k) t.y.push_back(k * sp);
    } else {  // back, halfway between the tracks
      for (int k = n - 2; k >= 0; --k) t.y.push_back((k + 0.5) * sp);
    }
    t.pass.resize(t.y.size(), p);
  }
  return t;
}

int CameraPath::pass_at(double s) const {
  if (tracks_.y.empty()) return 0;
  const size_t n = tracks_.y.size();
  double rem = std::max(0.0, s);
  for (size_t k = 0; k < n; ++k) {
    if (rem <= track_m_ || k + 1 == n) return tracks_.pass[k];
    rem -= track_m_ + M_PI * 0.5 * std::abs(tracks_.y[k + 1] - tracks_.y[k]);
    if (rem <= 0) return tracks_.pass[k + 1];
  }
  return tracks_.pass.back();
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
