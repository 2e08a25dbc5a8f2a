#pragma once
// The picture a text recogniser (tesseract) reads in the marker legibility
// check (issue 20): the printed band of a marker face, cut from a frontal
// render and binarised.
#include <opencv2/core.hpp>

#include "seamesh/core/camera.h"
#include "seamesh/core/pose.h"
#include "seamesh/render/view_poses.h"

namespace seamesh {

// The pixel rectangle, clipped to the image, that bounds the face's
// projection; fx/fy/cx/cy of `camera`, distortion ignored. Empty when a
// corner is behind the camera.
cv::Rect marker_face_rect(const MarkerFace& marker, const PinholeCamera& camera, const Pose& T_world_cam);

// Paints the checker corners out of `face_bgr` (the face's rectangle of a
// frontal render) and cuts its label line out: x in [0.12, 0.88] and y in
// [0.12, 0.75] of the face, which leaves out the printed frame and the
// smaller code line (synth/props.cc prints the label within x 0.16-0.84,
// y 0.23-0.69, the code at y 0.77-0.91, the checkers m/11 to m/11 + m/6 in
// from each side). Then grey, scaled to a fixed height (tesseract reads
// glyphs of a few tens of pixels best), Otsu threshold, dark blobs touching
// the cut's edge (frame remnants) whitened, and a white margin of a quarter
// of the height added. Returns CV_8UC1 black on white; an empty input gives
// an empty result.
cv::Mat marker_text_for_ocr(const cv::Mat& face_bgr);

}  // namespace seamesh
