#pragma once
// A small SVG chart helper for report.html: axes with "nice" ticks, line
// series, stacked areas and a legend. Output is a standalone <svg> element
// (inline in HTML, no scripts, no external fonts).
#include <string>
#include <vector>

namespace seamesh {

struct ChartSeries {
  std::string name;    // legend text (escaped on output)
  std::string color;   // CSS colour, e.g. "#1f77b4"
  std::vector<double> x, y;  // same length; non-finite y values break the line
  bool dashed = false;
};

struct ChartOptions {
  int width_px = 720;
  int height_px = 260;
  std::string title;    // drawn above the plot (escaped)
  std::string x_label;  // e.g. "frame" (escaped)
  std::string y_label;  // e.g. "time [ms]" (escaped)
  // Same scale on both axes (top views of trajectories), centred on the data.
  bool equal_aspect = false;
  // Include y = 0 in the range (counts, times).
  bool y_from_zero = false;
  // Smallest y range drawn, centred on the data, so that numerical noise on a
  // constant signal (roll of a planar motion) is not magnified into a curve.
  double min_y_span = 0.0;
};

// Roughly `target` evenly spaced round values (1, 2 or 5 times a power of ten)
// covering [lo, hi]. lo == hi gives a small range around the value.
std::vector<double> nice_ticks(double lo, double hi, int target);

// Escapes & < > " ' for XML/HTML text and attributes.
std::string escape_xml(const std::string& text);

// Line chart of the series. Series with no finite points are listed in the
// legend but draw nothing; with no data at all the plot says "no data".
std::string line_chart_svg(const ChartOptions& options, const std::vector<ChartSeries>& series);

// Stacked area chart: layer k is drawn between the sum of layers < k and the
// sum of layers <= k, over the shared x of layers[0]. Negative and
// non-finite values count as 0. Every layer must have layers[0].x.size() y values.
std::string stacked_area_svg(const ChartOptions& options, const std::vector<ChartSeries>& layers);

// A line whose colour follows a value per point (evo_ape --plot's trajectory
// coloured by error): each segment takes the colour of the mean of its end
// values on the jet map from value_min (blue) to value_max (red).
struct ColoredSeries {
  std::string name;                 // legend text
  std::vector<double> x, y, value;  // same length; a non-finite point breaks the line
  std::string value_label;          // e.g. "ATE [m]", named in the legend entry
};

// The jet colour map as "#rrggbb" of t in [0, 1] (clamped): blue, cyan,
// yellow, red.
std::string jet_color(double t);

// Line chart of `background` (drawn first, as line_chart_svg) and `colored`
// on top, with a colour bar from the smallest to the largest finite value
// (right of the title).
// Throws Error when colored's x, y and value differ in length.
std::string colored_line_chart_svg(const ChartOptions& options, const std::vector<ChartSeries>& background,
                                   const ColoredSeries& colored);

}  // namespace seamesh
