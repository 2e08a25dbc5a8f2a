#pragma once
// 95 % quantiles of chi2 with 2 and 3 degrees of freedom: the bound on a
// squared reprojection error, in units of the keypoint's octave variance, of
// a monocular observation (u, v) and of one with depth (u, v, u_right). The
// gates of matching by projection, of triangulation and of the optimisers.

namespace seamesh::tracking {

constexpr double kChi2Mono95 = 5.991, kChi2Stereo95 = 7.815;

}  // namespace seamesh::tracking
