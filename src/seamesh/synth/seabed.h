#pragma once
// The synthetic seabed: a procedural height field z = h(x, y) (world frame
// z up, metres) meshed on a regular grid, with a sand / gravel texture rich
// in corners (pebbles, shell fragments, ripples) for feature tracking.
#include <cstdint>

#include "seamesh/core/mesh.h"
#include "seamesh/synth/synth_options.h"

namespace seamesh::synth {

// The relief: five octaves of smooth value noise (wavelengths 6, 3, 1.5,
// 0.75 and 0.35 m) scaled by relief_m. Defined everywhere, deterministic in
// the seed, C2-continuous. With period_m > 0 (the uniform seabed) it is
// instead a smooth bump field repeating every period_m along x and y, of
// amplitude 0.25 x relief_m, and its low-pass is flat.
class SeabedRelief {
 public:
  SeabedRelief(double relief_m, uint64_t seed, double period_m = 0.0)
      : relief_m_(relief_m), seed_(seed), period_m_(period_m) {}
  // Seabed height at (x, y), metres.
  double height(double x, double y) const;
  // Only the long wavelengths (6 and 3 m): what a terrain-following vehicle
  // tracks, so the camera path stays smooth over small bumps.
  double height_lowpass(double x, double y) const;
  // Upward unit normal of the full relief (finite differences).
  void normal(double x, double y, double n[3]) const;

 private:
  double relief_m_;
  uint64_t seed_;
  double period_m_;
};

// Axis-aligned rectangle of the seabed, metres.
struct Extent {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  double width() const { return x1 - x0; }
  double depth() const { return y1 - y0; }
};

// The seabed mesh over `extent`: a grid of cells of about seabed_cell_m,
// two triangles per cell, counter-clockwise seen from above (normal +z),
// one texture page of about texel_m per texel (capped at 8192 texels a side:
// the texel grows for huge scenes). The page maps u = (x - x0) / width,
// v = (y1 - y) / depth (a top-down map, +y up). Vertex colours are the page
// colour under each vertex (for PLY-style rendering). With options.seabed
// "uniform" the page is one seamless tile of options.seabed_tile_m repeated,
// anchored at the world origin, so two places a whole number of tiles apart
// look the same.
TexturedMesh build_seabed(const SeabedRelief& relief, const Extent& extent, const SynthOptions& options);

}  // namespace seamesh::synth
