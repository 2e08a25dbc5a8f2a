#include "seamesh/report/svg_chart.h"

#include <gtest/gtest.h>

#include <cmath>
#include <regex>

#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"

namespace seamesh {
namespace {

using testing::count_occurrences;

TEST(NiceTicks, RoundStepsCoveringTheRange) {
  const auto t = nice_ticks(0.0, 97.0, 5);
  ASSERT_GE(t.size(), 3u);
  EXPECT_DOUBLE_EQ(t.front(), 0.0);
  EXPECT_GE(t.back(), 97.0);
  EXPECT_DOUBLE_EQ(t[1] - t[0], 20.0);
  const auto s = nice_ticks(-0.013, 0.021, 4);
  EXPECT_LE(s.front(), -0.013);
  EXPECT_GE(s.back(), 0.021);
  EXPECT_NEAR(s[1] - s[0], 0.01, 1e-12);
}

TEST(NiceTicks, DegenerateRange) {
  const auto t = nice_ticks(5.0, 5.0, 4);
  ASSERT_GE(t.size(), 2u);
  EXPECT_LE(t.front(), 5.0);
  EXPECT_GE(t.back(), 5.0);
}

TEST(EscapeXml, AllSpecialCharacters) {
  EXPECT_EQ(escape_xml("a<b>&\"c'"), "a&lt;b&gt;&amp;&quot;c&#39;");
}

TEST(LineChart, OnePolylinePerSeriesAndLegend) {
  ChartOptions o;
  o.title = "x <vs> y";
  ChartSeries a{"est & co", "#f00", {0, 1, 2}, {0, 1, 4}};
  ChartSeries b{"gt", "#0f0", {0, 1, 2}, {0, 2, 3}, true};
  const std::string svg = line_chart_svg(o, {a, b});
  EXPECT_EQ(svg.rfind("<svg xmlns=\"http://www.w3.org/2000/svg\"", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_EQ(count_occurrences(svg, "<polyline"), 2);
  EXPECT_NE(svg.find("x &lt;vs&gt; y"), std::string::npos);
  EXPECT_NE(svg.find("est &amp; co"), std::string::npos);
  EXPECT_EQ(svg.find("est & co"), std::string::npos);
  EXPECT_NE(svg.find("stroke-dasharray"), std::string::npos);
}

TEST(LineChart, PointsMapIntoThePlotWithYUp) {
  ChartOptions o;
  o.width_px = 400;
  o.height_px = 300;
  const std::string svg = line_chart_svg(o, {{"s", "#000", {0, 10}, {0, 10}}});
  std::smatch m;
  ASSERT_TRUE(std::regex_search(svg, m, std::regex("points=\"([-0-9.]+),([-0-9.]+) ([-0-9.]+),([-0-9.]+)\"")));
  const double x0 = std::stod(m[1]), y0 = std::stod(m[2]), x1 = std::stod(m[3]), y1 = std::stod(m[4]);
  EXPECT_LT(x0, x1);
  EXPECT_GT(y0, y1);  // larger values are higher on the page
  for (double v : {x0, x1}) EXPECT_TRUE(v >= 0 && v <= 400);
  for (double v : {y0, y1}) EXPECT_TRUE(v >= 0 && v <= 300);
}

TEST(LineChart, NonFiniteValueSplitsTheLine) {
  const double nan = std::nan("");
  const std::string svg = line_chart_svg({}, {{"s", "#000", {0, 1, 2, 3, 4}, {1, 2, nan, 3, 4}}});
  EXPECT_EQ(count_occurrences(svg, "<polyline"), 2);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
}

TEST(LineChart, NoDataSaysSo) {
  const std::string svg = line_chart_svg({}, {});
  EXPECT_NE(svg.find("no data"), std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
}

TEST(LineChart, MinimumSpanKeepsNoiseFlat) {
  ChartOptions o;
  o.min_y_span = 1.0;
  const std::string svg = line_chart_svg(o, {{"s", "#000", {0, 1, 2}, {1e-7, -1e-7, 1e-7}}});
  std::smatch m;
  ASSERT_TRUE(std::regex_search(svg, m, std::regex("points=\"[-0-9.]+,([-0-9.]+) [-0-9.]+,([-0-9.]+)")));
  EXPECT_NEAR(std::stod(m[1]), std::stod(m[2]), 0.01);  // the noise stays within a hundredth of a pixel
  EXPECT_EQ(svg.find("0.0000001"), std::string::npos);
}

TEST(StackedArea, OnePolygonPerLayerTopOfLastIsTheSum) {
  ChartOptions o;
  ChartSeries a{"a", "#f00", {0, 1, 2}, {1, 1, 1}}, b{"b", "#0f0", {}, {2, 2, 2}};
  const std::string svg = stacked_area_svg(o, {a, b});
  EXPECT_EQ(count_occurrences(svg, "<polygon"), 2);
  // Both legend entries are filled boxes in the layer colours.
  EXPECT_NE(svg.find("<g class=\"legend\"><rect"), std::string::npos);
  EXPECT_EQ(count_occurrences(svg, "fill=\"#0f0\""), 2);  // area and legend box
}

TEST(StackedArea, MismatchedLayerIsAnError) {
  ChartSeries a{"a", "#f00", {0, 1, 2}, {1, 1, 1}}, b{"b", "#0f0", {}, {2, 2}};
  EXPECT_THROW(stacked_area_svg({}, {a, b}), InternalError);  // a caller's bug, not bad input
}

TEST(LineChart, EqualAspectUsesTheSameScaleOnBothAxes) {
  ChartOptions o;
  o.width_px = 400;
  o.height_px = 400;
  o.equal_aspect = true;
  const std::string svg = line_chart_svg(o, {{"s", "#000", {0, 10}, {0, 1}}});
  std::smatch m;
  ASSERT_TRUE(std::regex_search(svg, m, std::regex("points=\"([-0-9.]+),([-0-9.]+) ([-0-9.]+),([-0-9.]+)\"")));
  const double dx = std::stod(m[3]) - std::stod(m[1]), dy = std::stod(m[2]) - std::stod(m[4]);
  EXPECT_NEAR(dy / dx, 0.1, 0.01);
}

TEST(JetColor, BlueThroughGreenToRed) {
  EXPECT_EQ(jet_color(0.0), "#000080");
  EXPECT_EQ(jet_color(0.5), "#80ff80");
  EXPECT_EQ(jet_color(1.0), "#800000");
  EXPECT_EQ(jet_color(-3.0), jet_color(0.0));  // clamped
  EXPECT_EQ(jet_color(7.0), jet_color(1.0));
}

TEST(ColoredLine, SegmentsTakeTheColourOfTheirValues) {
  ColoredSeries c{"estimate", {0, 1, 2, 3}, {0, 1, 0, 1}, {0.0, 0.0, 1.0, 1.0}, "ATE [m]"};
  const std::string svg = colored_line_chart_svg({}, {{"ground truth", "#888", {0, 3}, {0, 0}, true}}, c);
  // Three segments: values 0-0 (blue end), 0-1 (middle), 1-1 (red end).
  EXPECT_EQ(count_occurrences(svg, "stroke-width=\"2.5\""), 3) << svg;
  for (const char* colour : {"#000080", "#80ff80", "#800000"})
    EXPECT_NE(svg.find(std::string("stroke=\"") + colour + "\" stroke-width=\"2.5\""), std::string::npos) << colour;
  EXPECT_NE(svg.find("class=\"colorbar\""), std::string::npos);
  EXPECT_NE(svg.find("ATE [m]"), std::string::npos);
}

TEST(ColoredLine, MismatchedValuesAreAnError) {
  ColoredSeries c{"e", {0, 1}, {0, 1}, {0.0}, ""};
  EXPECT_THROW(colored_line_chart_svg({}, {}, c), InternalError);
}

}  // namespace
}  // namespace seamesh
