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

using S = SynthOptions;
using R = OptionRange;

OptionTable<S> make_table() {
  OptionTable<S> t("Synthetic data",
                   "Read only by `seamesh synth`. Its flags override these keys: `--frames`, `--seed`, `--threads`, "
                   "`--width`, `--height`, `--speed`, `--altitude`, `--fps`, `--water`, `--path`, `--passes`, `--seabed`. `seamesh demo` "
                   "does not read `Synth.*`; it has its own `--frames`, `--water` and `--seed` flags.");
  t.integer("Synth.frames", &S::frames, R::closed(1, 1000000), "frames", "Sequence length.");
  t.integer("Synth.width", &S::width, R::closed(16, 8192), "px", "Image width.");
  t.integer("Synth.height", &S::height, R::closed(16, 8192), "px", "Image height.");
  t.real("Synth.fps", &S::fps, R::left_open(0, 1000), "Hz",
         "Frame rate. With speed_mps it sets the motion per frame.");
  t.real("Synth.fx", &S::fx, R::above(0), "px", "Focal length in x (an ideal pinhole, no distortion).");
  t.real("Synth.fy", &S::fy, R::above(0), "px", "Focal length in y.");
  t.real("Synth.cx", &S::cx, R::any(), "px", "Principal point x; negative = the image centre, (width-1)/2.")
      .rule("below width");
  t.real("Synth.cy", &S::cy, R::any(), "px", "Principal point y; negative = the image centre, (height-1)/2.")
      .rule("below height");
  t.integer("Synth.seed", &S::seed, R::closed(0, 2147483647), "-",
            "Seeds everything random: scene, path perturbations and water noise.");
  t.choice("Synth.path", &S::path, {"loop", "lawnmower", "line", "survey"},
           "The camera path: a closed, slightly elliptic circuit, parallel survey tracks joined by half-circle "
           "turns, a straight transect along +x, or a long survey: `survey_passes` lawnmowers over the same "
           "area, flown back and forth (each odd pass flies back on the lines halfway between the tracks).");
  t.real("Synth.loop_laps", &S::loop_laps, R::left_open(0, 100), "laps",
         "Laps of the loop; past 1 the path revisits its start (a loop closure).");
  t.integer("Synth.lawnmower_tracks", &S::lawnmower_tracks, R::closed(1, 100), "tracks",
            "Parallel tracks of the lawnmower path.");
  t.real("Synth.lawnmower_spacing_m", &S::lawnmower_spacing_m, R::closed(0.2, 50), "m",
         "Distance between lawnmower tracks.");
  t.integer("Synth.survey_passes", &S::survey_passes, R::closed(1, 1000), "passes",
            "Passes of the `survey` path over its area (lawnmower_tracks tracks each, lawnmower_tracks - 1 on odd "
            "passes); raise it for a longer dive that revisits mapped ground (loop closure, bounded memory).")
      .rule("in [1, 1000]; the survey path needs lawnmower_tracks >= 2");
  t.real("Synth.altitude_m", &S::altitude_m, R::closed(0.3, 20), "m",
         "Camera height above the local seabed (terrain following of the relief's long wavelengths).");
  t.real("Synth.speed_mps", &S::speed_mps, R::left_open(0, 5), "m/s", "Speed along the path.");
  t.real("Synth.pitch_deg", &S::pitch_deg, R::closed(10, 90), "deg",
         "Camera tilt below the horizontal (forward-down); 90 is nadir.");
  t.real("Synth.wobble_deg", &S::wobble_deg, R::closed(0, 20), "deg",
         "Amplitude of a real vehicle's smooth roll and pitch perturbations.");
  t.real("Synth.heave_m", &S::heave_m, R::at_least(0), "m", "Amplitude of the vertical perturbation.")
      .rule("in [0, altitude_m / 2)");
  t.choice("Synth.seabed", &S::seabed, {"natural", "uniform"},
           "The seabed: `natural` (relief and texture that never repeat, with rocks and markers) or `uniform` "
           "(one `seabed_tile_m` texture tile of sand ripples and pebbles repeated over a relief of the same "
           "period, no rocks or markers). Use `uniform` to test loop detection on repeated structure, where "
           "every place looks alike.");
  t.real("Synth.seabed_tile_m", &S::seabed_tile_m, R::closed(0.1, 20), "m",
         "Side of the repeated tile of the `uniform` seabed (texture and relief); unused by `natural`. "
         "Smaller tiles repeat more often within one view.");
  t.real("Synth.seabed_cell_m", &S::seabed_cell_m, R::closed(0.01, 1), "m",
         "Cell size of the seabed height-field mesh.");
  t.real("Synth.texel_m", &S::texel_m, R::closed(0.001, 0.1), "m", "Texel size of the seabed texture.");
  t.real("Synth.relief_m", &S::relief_m, R::at_least(0), "m", "Amplitude of the long-wavelength relief.")
      .rule("in [0, 0.3 x altitude_m + 0.5]");
  t.integer("Synth.rocks", &S::rocks, R::closed(0, 1000), "-", "Number of rocks (none on a `uniform` seabed).");
  t.integer("Synth.markers", &S::markers, R::closed(0, 100), "-",
            "Boxes and plates with printed letters and digits, recorded in markers.csv (none on a `uniform` "
            "seabed).");
  t.real("Synth.pebbles_per_m2", &S::pebbles_per_m2, R::closed(0, 1000), "1/m^2",
         "Pebble density: fine texture for tracking.");
  t.real("Synth.max_depth_m", &S::max_depth_m, R::left_open(0.5, 13), "m",
         "Depth beyond this is written as 0 (none), like a sensor's range limit (16-bit depth at 5000 per metre "
         "ends at 13.1 m).");
  t.real("Synth.blur_sigma_px", &S::blur_sigma_px, R::closed(0, 5), "px",
         "Gaussian blur of the rendered colour (the optics' point spread, so silhouettes are not aliased); 0 = "
         "none.");
  t.real("Synth.stereo_baseline_m", &S::stereo_baseline_m, R::closed(0, 2), "m",
         "Renders a right camera this far along the left camera's x axis as well (an ideal rectified pair): "
         "right/, exact disparity/ and Camera.bf = fx x baseline in settings.yaml; 0 = none. Same as "
         "`--stereo`.");
  t.text("Synth.water", &S::water, "-",
         "`none`, or a Jerlov type (I IA IB II III 1 3 5 7 9): degrades the colour images and writes water.yaml.")
      .rule("none, I, IA, IB, II, III, 1, 3, 5, 7 or 9");
  t.integer("Synth.threads", &S::threads, R::closed(0, 256), "threads",
            "Render threads; 0 = all cores. The output does not depend on it.");
  t.cross_check([](const S& o) {
    if (!(o.cx < o.width)) throw SettingsError(fmt::format("key 'Synth.cx' must be below width (got {})", o.cx));
    if (!(o.cy < o.height)) throw SettingsError(fmt::format("key 'Synth.cy' must be below height (got {})", o.cy));
    if (!(o.heave_m < o.altitude_m * 0.5))
      throw SettingsError(fmt::format("key 'Synth.heave_m' must be below altitude_m / 2 (got {})", o.heave_m));
    if (!(o.relief_m <= 0.3 * o.altitude_m + 0.5))
      throw SettingsError(fmt::format(
          "key 'Synth.relief_m' must be at most 0.3 x altitude_m + 0.5 so the camera stays clear (got {})",
          o.relief_m));
    if (o.path == "survey" && o.lawnmower_tracks < 2)
      throw SettingsError(fmt::format(
          "key 'Synth.lawnmower_tracks' must be at least 2 for the survey path (got {})", o.lawnmower_tracks));
    if (o.water != "none") {
#ifdef SEAMESH_HAVE_WATER
      const auto& types = jerlov_types();
      if (std::find(types.begin(), types.end(), o.water) == types.end())
        throw SettingsError(fmt::format("key 'Synth.water': unknown water type '{}' (use none or one of {})", o.water,
                                        fmt::join(types, " ")));
#else
      throw SettingsError(
          fmt::format("key 'Synth.water': '{}' needs the water library, which this build lacks", o.water));
#endif
    }
  });
  return t;
}

}  // namespace

const OptionTable<SynthOptions>& synth_option_table() {
  static const OptionTable<SynthOptions> table = make_table();
  return table;
}

void SynthOptions::check() const { synth_option_table().check(*this); }

PinholeCamera SynthOptions::camera() const { return PinholeCamera(width, height, fx, fy, cx_px(), cy_px()); }

SynthOptions read_synth_options(const Settings& s) { return synth_option_table().read(s); }

}  // namespace seamesh
