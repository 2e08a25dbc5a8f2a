#pragma once
// The whole synthetic scene: seabed, rocks and markers placed where the
// camera path looks, merged into one textured mesh in the world frame (z up).
#include <vector>

#include "seamesh/core/mesh.h"
#include "seamesh/synth/camera_path.h"
#include "seamesh/synth/props.h"
#include "seamesh/synth/seabed.h"
#include "seamesh/synth/synth_options.h"

namespace seamesh::synth {

struct SynthScene {
  TexturedMesh mesh;                 // everything, world frame, textured
  std::vector<SynthMarker> markers;  // what is printed where
  Extent extent;                     // seabed rectangle
  size_t seabed_faces = 0, rock_faces = 0, marker_faces = 0;
};

// Builds the scene for `options` seen along `path`. Deterministic in
// options.seed. The seabed covers every ray of the path's views up to
// 3 x max_depth_m, so no background shows below the horizon. A "uniform"
// seabed (options.seabed) gets no rocks or markers.
SynthScene build_scene(const SynthOptions& options, const CameraPath& path, const SeabedRelief& relief);

}  // namespace seamesh::synth
