#include "seamesh/synth/synth_options.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "seamesh/core/error.h"
#ifdef SEAMESH_HAVE_WATER
#include "seamesh/water/water_model.h"
#endif

namespace seamesh {

namespace {

void require(bool ok, const char* key, const std::string& what) {
  if (!ok) throw SettingsError(fmt::format("Synth.{}: {}", key, what));
}

}  // namespace

void SynthOptions::check() const {
  require(frames >= 1 && frames <= 1000000, "frames", fmt::format("must be in [1, 1e6] (got {})", frames));
  require(width >= 16 && width <= 8192, "width", fmt::format("must be in [16, 8192] (got {})", width));
  require(height >= 16 && height <= 8192, "height", fmt::format("must be in [16, 8192] (got {})", height));
  require(fps > 0 && fps <= 1000, "fps", fmt::format("must be in (0, 1000] (got {})", fps));
  require(fx > 0 && std::isfinite(fx), "fx", fmt::format("must be > 0 (got {})", fx));
  require(fy > 0 && std::isfinite(fy), "fy", fmt::format("must be > 0 (got {})", fy));
  require(cx < width, "cx", fmt::format("must be < width (got {})", cx));
  require(cy < height, "cy", fmt::format("must be < height (got {})", cy));
  require(path == "loop" || path == "lawnmower" || path == "line", "path",
          fmt::format("must be loop, lawnmower or line (got '{}')", path));
  require(loop_laps > 0 && loop_laps <= 100, "loop_laps", fmt::format("must be in (0, 100] (got {})", loop_laps));
  require(lawnmower_tracks >= 1 && lawnmower_tracks <= 100, "lawnmower_tracks",
          fmt::format("must be in [1, 100] (got {})", lawnmower_tracks));
  require(lawnmower_spacing_m >= 0.2 && lawnmower_spacing_m <= 50, "lawnmower_spacing_m",
          fmt::format("must be in [0.2, 50] (got {})", lawnmower_spacing_m));
  require(altitude_m >= 0.3 && altitude_m <= 20, "altitude_m", fmt::format("must be in [0.3, 20] (got {})", altitude_m));
  require(speed_mps > 0 && speed_mps <= 5, "speed_mps", fmt::format("must be in (0, 5] (got {})", speed_mps));
  require(pitch_deg >= 10 && pitch_deg <= 90, "pitch_deg", fmt::format("must be in [10, 90] (got {})", pitch_deg));
  require(wobble_deg >= 0 && wobble_deg <= 20, "wobble_deg", fmt::format("must be in [0, 20] (got {})", wobble_deg));
  require(heave_m >= 0 && heave_m < altitude_m * 0.5, "heave_m",
          fmt::format("must be in [0, altitude_m / 2) (got {})", heave_m));
  require(seabed_cell_m >= 0.01 && seabed_cell_m <= 1, "seabed_cell_m",
          fmt::format("must be in [0.01, 1] (got {})", seabed_cell_m));
  require(texel_m >= 0.001 && texel_m <= 0.1, "texel_m", fmt::format("must be in [0.001, 0.1] (got {})", texel_m));
  require(relief_m >= 0 && relief_m <= 0.3 * altitude_m + 0.5, "relief_m",
          fmt::format("must be in [0, 0.3 * altitude_m + 0.5] so the camera stays clear (got {})", relief_m));
  require(rocks >= 0 && rocks <= 1000, "rocks", fmt::format("must be in [0, 1000] (got {})", rocks));
  require(markers >= 0 && markers <= 100, "markers", fmt::format("must be in [0, 100] (got {})", markers));
  require(pebbles_per_m2 >= 0 && pebbles_per_m2 <= 1000, "pebbles_per_m2",
          fmt::format("must be in [0, 1000] (got {})", pebbles_per_m2));
  require(max_depth_m > 0.5 && max_depth_m <= 13.0, "max_depth_m",
          fmt::format("must be in (0.5, 13] (16-bit depth at 5000 per metre ends at 13.1 m; got {})", max_depth_m));
  require(blur_sigma_px >= 0 && blur_sigma_px <= 5, "blur_sigma_px",
          fmt::format("must be in [0, 5] (got {})", blur_sigma_px));
  require(threads >= 0 && threads <= 256, "threads", fmt::format("must be in [0, 256] (got {})", threads));
  if (water != "none") {
#ifdef SEAMESH_HAVE_WATER
    const auto& types = jerlov_types();
    if (std::find(types.begin(), types.end(), water) == types.end())
      throw SettingsError(fmt::format("Synth.water: unknown water type '{}' (use none or one of {})", water,
                                      fmt::join(types, " ")));
#else
    throw SettingsError(fmt::format("Synth.water: '{}' needs the water library, which this build lacks", water));
#endif
  }
}

PinholeCamera SynthOptions::camera() const { return PinholeCamera(width, height, fx, fy, cx_px(), cy_px()); }

SynthOptions read_synth_options(const Settings& s) {
  SynthOptions o;
  o.frames = s.get_int_or("Synth.frames", o.frames, 1, 1000000);
  o.width = s.get_int_or("Synth.width", o.width, 16, 8192);
  o.height = s.get_int_or("Synth.height", o.height, 16, 8192);
  o.fps = s.get_double_or("Synth.fps", o.fps, 1e-3, 1000);
  o.fx = s.get_double_or("Synth.fx", o.fx, 1e-3);
  o.fy = s.get_double_or("Synth.fy", o.fy, 1e-3);
  o.cx = s.get_double_or("Synth.cx", o.cx);
  o.cy = s.get_double_or("Synth.cy", o.cy);
  o.seed = (uint64_t)s.get_int_or("Synth.seed", (int)o.seed, 0);
  o.path = s.get_choice_or("Synth.path", o.path, {"loop", "lawnmower", "line"});
  o.loop_laps = s.get_double_or("Synth.loop_laps", o.loop_laps, 1e-3, 100);
  o.lawnmower_tracks = s.get_int_or("Synth.lawnmower_tracks", o.lawnmower_tracks, 1, 100);
  o.lawnmower_spacing_m = s.get_double_or("Synth.lawnmower_spacing_m", o.lawnmower_spacing_m, 0.2, 50);
  o.altitude_m = s.get_double_or("Synth.altitude_m", o.altitude_m, 0.3, 20);
  o.speed_mps = s.get_double_or("Synth.speed_mps", o.speed_mps, 1e-3, 5);
  o.pitch_deg = s.get_double_or("Synth.pitch_deg", o.pitch_deg, 10, 90);
  o.wobble_deg = s.get_double_or("Synth.wobble_deg", o.wobble_deg, 0, 20);
  o.heave_m = s.get_double_or("Synth.heave_m", o.heave_m, 0, 10);
  o.seabed_cell_m = s.get_double_or("Synth.seabed_cell_m", o.seabed_cell_m, 0.01, 1);
  o.texel_m = s.get_double_or("Synth.texel_m", o.texel_m, 0.001, 0.1);
  o.relief_m = s.get_double_or("Synth.relief_m", o.relief_m, 0, 10);
  o.rocks = s.get_int_or("Synth.rocks", o.rocks, 0, 1000);
  o.markers = s.get_int_or("Synth.markers", o.markers, 0, 100);
  o.pebbles_per_m2 = s.get_double_or("Synth.pebbles_per_m2", o.pebbles_per_m2, 0, 1000);
  o.max_depth_m = s.get_double_or("Synth.max_depth_m", o.max_depth_m, 0.5, 13);
  o.blur_sigma_px = s.get_double_or("Synth.blur_sigma_px", o.blur_sigma_px, 0, 5);
  // Jerlov types 1 3 5 7 9 read as numbers from YAML (`Synth.water: 5`).
  try {
    o.water = s.get_string_or("Synth.water", o.water);
  } catch (const SettingsError&) {
    const double w = s.get_double("Synth.water");
    if (w != std::floor(w)) throw SettingsError(fmt::format("Synth.water: {} is not a water type (settings '{}')", w, s.source()));
    o.water = std::to_string((int)w);
  }
  o.threads = s.get_int_or("Synth.threads", o.threads, 0, 256);
  try {
    o.check();
  } catch (const SettingsError& e) {
    throw SettingsError(fmt::format("{} (settings '{}')", e.what(), s.source()));
  }
  return o;
}

}  // namespace seamesh
