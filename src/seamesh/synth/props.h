#pragma once
// Objects on the synthetic seabed: rocks, and man-made markers (boxes and
// plates) carrying large printed letters and digits, as in the paper's FLSea
// dives, where the readability of marker text in the map is a quality test.
#include <Eigen/Core>
#include <string>

#include "seamesh/core/mesh.h"
#include "seamesh/synth/random.h"

namespace seamesh::synth {

struct SynthMarker {
  std::string kind;   // "box" or "plate"
  std::string label;  // the large text on every printed face, e.g. "K7"
  std::string code;   // a smaller three-digit line under it on the top face, e.g. "418"
  // World frame (z up): centre of the printed top face, its unit normal, and
  // the unit direction in which the text reads (left to right).
  Eigen::Vector3d top_center_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d top_normal_world = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d text_right_world = Eigen::Vector3d::UnitX();
  double top_width_m = 0, top_height_m = 0;  // extent of the top face along text_right and across it
};

// A rock: a noise-displaced icosphere (320 faces) of about `radius_m`,
// flattened, turned by `yaw_rad`, and sunk a quarter of its height below
// `base_world` (a point on the seabed). Textured (one 256x256 page, grey-brown
// granite with speckles, cracks and algae), outward normals.
TexturedMesh make_rock(const Eigen::Vector3d& base_world, double radius_m, double yaw_rad, Rng& rng);

// A marker box or plate as described by `marker` (its top face fixes the
// pose). A box has sides of top_width_m and height = top_width_m; a plate is
// 4 cm thick. Each face has its own texture page: printed faces show the
// label (and the code on top) in black on a coloured ground, framed, with
// checker corners; thin sides show hazard stripes. depth_m: how far the body
// extends below the top face.
TexturedMesh make_marker(const SynthMarker& marker, double depth_m, Rng& rng);

// Appends `src` to `dst` (vertex and page indices shifted). Both must be
// textured or `dst` empty.
void append_mesh(TexturedMesh& dst, const TexturedMesh& src);

}  // namespace seamesh::synth
