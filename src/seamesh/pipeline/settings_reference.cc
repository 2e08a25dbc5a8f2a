#include "seamesh/pipeline/settings_reference.h"

#include "seamesh/core/camera_settings.h"
#include "seamesh/io/dataset.h"
#include "seamesh/mapping/mapping_options.h"
#include "seamesh/pipeline/pipeline_options.h"
#include "seamesh/synth/synth_options.h"
#include "seamesh/tracking/tracker.h"
#include "seamesh/water/enhancer.h"
#include "seamesh/water/track_image.h"

namespace seamesh {

std::vector<OptionSection> settings_reference() {
  OptionSection camera{
      "Camera and dataset",
      "The camera keys are read by `run`, `demo`, `track` and `map`; `DepthMapFactor`, `Dataset.*` and "
      "`Camera.fps` also by `degrade`, `enhance` and `eval image`. The intrinsics are required unless the "
      "dataset format has a published camera (only `icl`: 640x480, fx 481.2, fy 480, cx 319.5, cy 239.5). "
      "ORB-SLAM3's `Camera1.*` keys are read in place of `Camera.*` when `Camera1.fx` is given (the size from "
      "`Camera1.*` if given, else from `Camera.*`).",
      camera_option_docs()};
  for (const auto& o : dataset_option_table().section().options) camera.options.push_back(o);

  OptionSection enhance = enhance_option_table().section();
  for (const auto& o : track_image_option_table().section().options) enhance.options.push_back(o);

  return {camera, enhance, tracking_option_table().section(), mapping_option_table().section(),
          pipeline_option_table().section(), synth_option_table().section()};
}

void check_all_settings(const Settings& s) {
  if (has_camera(s)) read_camera(s);
  read_camera_timing(s);
  read_dataset_options(s);
  read_enhance_options(s);
  read_track_image_options(s);
  read_tracking_options(s);
  read_mapping_options(s);
  read_pipeline_options(s);
  read_synth_options(s);
}

}  // namespace seamesh
