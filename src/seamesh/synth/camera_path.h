#pragma once
// The camera path of a synthetic sequence: an AUV flying at constant speed
// and altitude above the seabed's long-wavelength relief, camera tilted
// forward-down, with the small smooth roll / pitch / heave of a real vehicle.
// Every pose is a smooth function of time (no jumps), so a feature tracker at
// the sequence's frame rate can follow it.
#include <functional>
#include <vector>

#include "seamesh/core/pose.h"
#include "seamesh/synth/synth_options.h"

namespace seamesh::synth {

class CameraPath {
 public:
  // ground_lowpass(x, y): the seabed height the vehicle follows.
  // Throws SettingsError when the path type cannot be built from the
  // options (a lawnmower too short for its turns).
  CameraPath(const SynthOptions& options, std::function<double(double, double)> ground_lowpass);

  // T_world_cam at time t_s seconds from the start (world: z up, see synth_options.h).
  Pose T_world_cam(double t_s) const;
  // Horizontal position (x, y) and heading (radians from +x, counter-clockwise)
  // of the vehicle after travelling s_m metres.
  void planar(double s_m, double& x, double& y, double& heading_rad) const;
  double length_m() const { return length_m_; }
  // Length of each straight track of a lawnmower or survey path, metres.
  double track_length_m() const { return track_m_; }
  // The survey pass (0, 1, ...) the vehicle is on after s_m metres: the pass
  // of the track it flies or of the track a turn leads to; 0 on other paths.
  int pass_at(double s_m) const;

  // The tracks of a lawnmower or survey path: lines y = const flown along
  // +x, -x, +x, ... between x = 0 and x = track length, joined by half-circle
  // turns of radius |y[k+1] - y[k]| / 2; pass[k] is each track's survey pass.
  struct Tracks {
    std::vector<double> y;
    std::vector<int> pass;
  };
  static Tracks tracks(const SynthOptions& options);

 private:
  SynthOptions o_;
  std::function<double(double, double)> ground_;
  double length_m_ = 0;
  double loop_radius_m_ = 0;
  double track_m_ = 0;  // lawnmower and survey track length
  Tracks tracks_;
  double phase_[6] = {0, 0, 0, 0, 0, 0};
};

}  // namespace seamesh::synth
