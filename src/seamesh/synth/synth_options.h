#pragma once
// Options of the synthetic underwater RGB-D sequence generator (`seamesh
// synth`, `seamesh demo`), settings keys Synth.*.
//
// The world frame of every synthetic sequence: z UP, x/y horizontal, metres;
// the seabed's mean level is z = 0 and the path starts at the origin's
// (x, y) heading along +x. groundtruth.txt holds T_world_cam in this frame
// (camera frame as everywhere in seamesh: x right, y down, z forward).
#include <cstdint>
#include <string>

#include "seamesh/core/camera.h"
#include "seamesh/core/option_table.h"
#include "seamesh/core/settings.h"

namespace seamesh {

struct SynthOptions {
  // Sequence length and camera (an ideal pinhole: no distortion, so raw =
  // undistorted, and settings.yaml has k1..k3 = 0).
  int frames = 300;
  int width = 640, height = 480;
  double fps = 30.0;
  double fx = 525.0, fy = 525.0;
  // Principal point; negative = the image centre ((width-1)/2, (height-1)/2).
  double cx = -1.0, cy = -1.0;

  // Everything random (scene, path perturbations, water noise) derives from it.
  uint64_t seed = 1;

  // Camera path:
  //   loop       a closed, slightly elliptic circuit flown loop_laps times
  //              (default 1.15: the last 15 % revisits the start: a loop closure)
  //   lawnmower  lawnmower_tracks parallel tracks joined by half-circle turns
  //   line       a straight transect along +x
  //   survey     survey_passes lawnmowers over one area, back and forth: odd
  //              passes fly back on the lines halfway between the tracks
  std::string path = "loop";
  double loop_laps = 1.15;
  int lawnmower_tracks = 3;
  double lawnmower_spacing_m = 2.0;  // distance between tracks
  int survey_passes = 3;
  // Height of the camera above the local seabed (terrain following of the
  // relief's long wavelengths), metres; the AUVs of the paper's FLSea dives fly 1.5-4 m.
  double altitude_m = 2.5;
  // Speed along the path, m/s (0.5 m/s at 30 fps: 1.7 cm per frame).
  double speed_mps = 0.5;
  // Camera tilt below the horizontal (forward-down), degrees: 90 = nadir.
  double pitch_deg = 50.0;
  // Amplitude of the smooth roll / pitch / heave perturbations of a real
  // vehicle (sum of two sinusoids at 0.13 and 0.31 Hz), degrees and metres.
  double wobble_deg = 1.5;
  double heave_m = 0.05;

  // Seabed kind:
  //   natural  non-repeating relief and texture, with rocks and markers
  //   uniform  one seabed_tile_m square texture tile (sand ripples, pebbles)
  //            repeated everywhere over an equally periodic relief, and no
  //            rocks or markers: every place looks like every other (repeated
  //            structure, for the precision of loop detection)
  std::string seabed = "natural";
  double seabed_tile_m = 1.0;

  // Scene. The seabed covers what the path sees (up to max_depth_m away) plus
  // a margin; cell size of the height-field mesh and texel size of its texture.
  double seabed_cell_m = 0.08;
  double texel_m = 0.006;
  double relief_m = 0.35;   // amplitude of the long-wavelength relief
  int rocks = 30;
  int markers = 6;          // boxes and plates with printed letters and digits
  double pebbles_per_m2 = 90.0;

  // Depth beyond this many metres is written as 0 (none), like a sensor's range.
  double max_depth_m = 10.0;
  // Gaussian blur of the rendered colour (pixels), standing in for the optics'
  // point spread so silhouettes are not aliased; 0 = none.
  double blur_sigma_px = 0.6;

  // Stereo: the right camera's offset along the left camera's x axis, m
  // (a rectified pair, bf = fx x baseline); 0 = no right camera.
  double stereo_baseline_m = 0.0;

  // Water: "none" (clean) or a Jerlov type accepted by water_preset()
  // (I IA IB II III 1 3 5 7 9), applied with degrade_image().
  std::string water = "none";

  // Threads generate_sequence() renders frames with (0 = hardware threads).
  // Output bytes do not depend on it.
  int threads = 0;

  // Throws SettingsError naming the field (as its Synth.* key) when a value
  // is out of range or a choice unknown.
  void check() const;

  // Principal point after applying the "negative = centre" rule.
  double cx_px() const { return cx < 0 ? 0.5 * (width - 1) : cx; }
  double cy_px() const { return cy < 0 ? 0.5 * (height - 1) : cy; }
  PinholeCamera camera() const;
  double duration_s() const { return frames / fps; }
};

// The declaration of every Synth.* key (`Synth.<field>`).
const OptionTable<SynthOptions>& synth_option_table();

// Reads the Synth.* keys, each defaulting to the value above. Throws
// SettingsError naming the key.
SynthOptions read_synth_options(const Settings& s);

}  // namespace seamesh
