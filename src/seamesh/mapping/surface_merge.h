#pragma once
// The geometry of merging a surface laid twice (MeshMapper::
// merge_duplicate_surfaces): which faces of a set are copies of one surface
// made at different times, which copy is kept, and which faces of the other
// are removed. Pure: it sees triangles and scores, not the mapper.
//
// Two faces are copies when they were made more than min_seq_gap frames
// apart, share no vertex, their normals differ by less than max_angle_deg
// (either orientation), and an inner point of one lies within distance_m of
// the other's plane and inside it along its normal. The copies fall into
// sheets by the pass that made them (slices of min_seq_gap frames of
// created_seq: not by connectivity, as a gradually drifting pass is joined
// to the earlier one through the faces between them); the sheets are
// ranked by their area-weighted texture score (older first on a tie; or by
// age alone with keep_older), and,
// best sheet first, a face is removed when all its inner sample points are
// covered by faces already kept of better sheets. So a face is removed
// only where another covers it (no hole opens, up to slivers at the kept
// sheet's border), and a face only partly covered stays (a band one face
// wide where the sheets meet may stay doubled).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

namespace seamesh {

struct MergeFace {
  int id = -1;                          // the caller's face id
  Eigen::Vector3i v;                    // vertex ids: faces sharing one are neighbours
  std::array<Eigen::Vector3d, 3> p;     // vertex positions, world frame, metres
  int created_seq = -1;                 // the frame that made it
  double texture_score = 0;             // its texture's view score (0: none)
};

struct SurfaceMergeOptions {
  double distance_m = 0.05;     // > 0
  double max_angle_deg = 30.0;  // in (0, 90)
  int min_seq_gap = 25;         // faces made at most this many frames apart are never copies
  // Which sheet is kept first: the better textured (area-weighted texture
  // score), or the older.
  bool keep_older = false;
};

struct SurfaceMergePlan {
  std::vector<int> remove;  // ids of the faces to remove, increasing
  // Ids of the kept faces at the seam, increasing: kept copies that overlap
  // a removed face, and kept faces that share a vertex with one.
  std::vector<int> seam;
  int duplicated = 0;       // faces with a copy (before the merge)
};

// Degenerate faces (zero area) are never copies. Cost: the faces given,
// times the faces near each (a spatial hash of cells about a face's size).
SurfaceMergePlan plan_surface_merge(const std::vector<MergeFace>& faces, const SurfaceMergeOptions& options);

}  // namespace seamesh
