#pragma once
// Whether a run computes depth from stereo pairs, and the stage that does.
#include <memory>

#include "seamesh/core/camera.h"
#include "seamesh/core/settings.h"
#include "seamesh/io/dataset.h"
#include "seamesh/stereo/stereo_depth.h"

namespace seamesh {

// The stereo depth stage of a run on `ds`, or nullptr when the run uses the
// dataset's depth (StereoDepth.enable; auto: stereo when the dataset has
// right images and no depth). bf is Camera.bf (required for stereo), the
// calibration StereoDepth.calibration or LEFT.* / RIGHT.*. Throws
// SettingsError naming the key when Camera.bf is missing, when it or the
// camera disagree with the calibration's rectified pair, or when stereo is
// asked for a dataset without right images, or for EuRoC (raw images)
// without a calibration.
std::unique_ptr<StereoDepth> make_stereo_stage(const Dataset& ds, const PinholeCamera& camera, const Settings& s);

}  // namespace seamesh
