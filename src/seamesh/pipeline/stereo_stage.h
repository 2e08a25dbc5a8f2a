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

// A EuRoC stereo folder calibrated by its own cam0/sensor.yaml and
// cam1/sensor.yaml (no StereoDepth.calibration, no LEFT.* keys, stereo not
// off): sets the Camera.* keys (the rectified left camera) and Camera.bf
// that the settings lack, as ORB-SLAM2's EuRoC.yaml would give them, so the
// tracker and the stereo stage agree. Does nothing for other datasets.
// Throws IoError naming the file when a sensor.yaml is malformed.
void complete_stereo_camera_from_dataset(const Dataset& ds, Settings* s);

}  // namespace seamesh
