#include "seamesh/pipeline/pipeline_options.h"

#include <fmt/format.h>

#include "seamesh/core/error.h"

namespace seamesh {

void PipelineOptions::check() const {
  if (first_frame < 0) throw SettingsError(fmt::format("Pipeline.first_frame must be >= 0, got {}", first_frame));
  if (last_frame >= 0 && last_frame <= first_frame)
    throw SettingsError(fmt::format("Pipeline frame range [{}, {}) is empty", first_frame, last_frame));
  if (!(rate > 0 && rate <= 100)) throw SettingsError(fmt::format("Pipeline.rate must be in (0, 100], got {}", rate));
  if (drop_every < 0 || drop_every == 1)
    throw SettingsError(fmt::format("Pipeline.drop_every must be 0 (off) or >= 2, got {}", drop_every));
  if (queue_capacity < 1) throw SettingsError("Pipeline.queue_capacity must be >= 1");
  if (save_every_keyframes < 0) throw SettingsError("Output.save_every_keyframes must be >= 0");
  if (feature_stats_every < 0) throw SettingsError("Output.feature_stats_every must be >= 0");
  if (preview_width < 16 || preview_height < 16) throw SettingsError("Output.preview_width/height must be >= 16");
}

const char* to_string(BadFramePolicy p) { return p == BadFramePolicy::kSkip ? "skip" : "stop"; }

PipelineOptions read_pipeline_options(const Settings& s) {
  PipelineOptions o;
  o.realtime = s.get_bool_or("Pipeline.realtime", o.realtime);
  o.first_frame = s.get_int_or("Pipeline.first_frame", o.first_frame, 0);
  o.last_frame = s.get_int_or("Pipeline.last_frame", o.last_frame, -1);
  o.rate = s.get_double_or("Pipeline.rate", o.rate, 1e-3, 100);
  o.drop_every = s.get_int_or("Pipeline.drop_every", o.drop_every, 0);
  o.queue_capacity = s.get_int_or("Pipeline.queue_capacity", o.queue_capacity, 1, 1000);
  o.save_every_keyframes = s.get_int_or("Output.save_every_keyframes", o.save_every_keyframes, 0);
  o.feature_stats_every = s.get_int_or("Output.feature_stats_every", o.feature_stats_every, 0);
  o.preview_width = s.get_int_or("Output.preview_width", o.preview_width, 16, 8192);
  o.preview_height = s.get_int_or("Output.preview_height", o.preview_height, 16, 8192);
  o.on_bad_frame = s.get_choice_or("Pipeline.on_bad_frame", to_string(o.on_bad_frame), {"stop", "skip"}) == "skip"
                       ? BadFramePolicy::kSkip
                       : BadFramePolicy::kStop;
  o.check();
  return o;
}

}  // namespace seamesh
