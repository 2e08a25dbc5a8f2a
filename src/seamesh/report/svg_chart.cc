#include "seamesh/report/svg_chart.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

constexpr double kLeft = 62, kRight = 16, kTop = 46, kBottom = 42;

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2f", v);
  // Trim "12.50" -> "12.5", "3.00" -> "3" to keep the SVG small.
  std::string s = buf;
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s == "-0" ? "0" : s;
}

std::string tick_label(double v, double step) {
  char buf[32];
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  std::snprintf(buf, sizeof(buf), "%.*f", std::min(decimals, 6), std::abs(v) < step * 1e-6 ? 0.0 : v);
  return buf;
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool valid() const { return lo <= hi; }
};

// Axes, grid, labels and legend around a plot area; data drawn via to_px.
class Frame {
 public:
  Frame(const ChartOptions& o, Range xr, Range yr) : o_(o) {
    pw_ = std::max(10.0, o.width_px - kLeft - kRight);
    ph_ = std::max(10.0, o.height_px - kTop - kBottom);
    if (!xr.valid()) xr = {0, 1};
    if (!yr.valid()) yr = {0, 1};
    if (yr.hi - yr.lo < o.min_y_span) {
      const double c = 0.5 * (yr.lo + yr.hi);
      yr = {c - 0.5 * o.min_y_span, c + 0.5 * o.min_y_span};
    }
    if (o.y_from_zero) {
      yr.lo = std::min(yr.lo, 0.0);
      yr.hi = std::max(yr.hi, 0.0);
    }
    if (o.equal_aspect) {
      // One metre is the same length on both axes: widen the tighter axis.
      const double sx = std::max(xr.hi - xr.lo, 1e-9) / pw_, sy = std::max(yr.hi - yr.lo, 1e-9) / ph_;
      const double s = std::max(sx, sy) * 1.05;
      const double cx = 0.5 * (xr.lo + xr.hi), cy = 0.5 * (yr.lo + yr.hi);
      xr = {cx - 0.5 * s * pw_, cx + 0.5 * s * pw_};
      yr = {cy - 0.5 * s * ph_, cy + 0.5 * s * ph_};
    }
    xt_ = nice_ticks(xr.lo, xr.hi, std::max(2, static_cast<int>(pw_ / 90)));
    yt_ = nice_ticks(yr.lo, yr.hi, std::max(2, static_cast<int>(ph_ / 45)));
    if (o.equal_aspect) {
      x0_ = xr.lo, x1_ = xr.hi, y0_ = yr.lo, y1_ = yr.hi;
    } else {
      // Snap the range to the outer ticks, so the axes end on labelled values.
      x0_ = std::min(xr.lo, xt_.front()), x1_ = std::max(xr.hi, xt_.back());
      y0_ = std::min(yr.lo, yt_.front()), y1_ = std::max(yr.hi, yt_.back());
      if (!o.y_from_zero || yr.lo < 0) y0_ = std::min(y0_, yt_.front());
    }
    if (x1_ - x0_ < 1e-12) x1_ = x0_ + 1;
    if (y1_ - y0_ < 1e-12) y1_ = y0_ + 1;
  }

  double px(double x) const { return kLeft + (x - x0_) / (x1_ - x0_) * pw_; }
  double py(double y) const { return kTop + ph_ - (y - y0_) / (y1_ - y0_) * ph_; }

  std::string open() const {
    std::string s = "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"chart\" width=\"" + std::to_string(o_.width_px) +
                    "\" height=\"" + std::to_string(o_.height_px) + "\" viewBox=\"0 0 " + std::to_string(o_.width_px) +
                    " " + std::to_string(o_.height_px) + "\" font-family=\"sans-serif\" font-size=\"11\">\n";
    if (!o_.title.empty())
      s += "<text x=\"" + num(kLeft) + "\" y=\"16\" font-size=\"13\" font-weight=\"bold\">" + escape_xml(o_.title) +
           "</text>\n";
    s += "<rect x=\"" + num(kLeft) + "\" y=\"" + num(kTop) + "\" width=\"" + num(pw_) + "\" height=\"" + num(ph_) +
         "\" fill=\"#fafbfc\" stroke=\"#888\"/>\n";
    const double xstep = xt_.size() > 1 ? xt_[1] - xt_[0] : 1, ystep = yt_.size() > 1 ? yt_[1] - yt_[0] : 1;
    for (double t : xt_) {
      if (t < x0_ - 1e-9 || t > x1_ + 1e-9) continue;
      s += "<line x1=\"" + num(px(t)) + "\" y1=\"" + num(kTop) + "\" x2=\"" + num(px(t)) + "\" y2=\"" + num(kTop + ph_) +
           "\" stroke=\"#e3e6ea\"/>";
      s += "<text x=\"" + num(px(t)) + "\" y=\"" + num(kTop + ph_ + 14) + "\" text-anchor=\"middle\">" +
           tick_label(t, xstep) + "</text>\n";
    }
    for (double t : yt_) {
      if (t < y0_ - 1e-9 || t > y1_ + 1e-9) continue;
      s += "<line x1=\"" + num(kLeft) + "\" y1=\"" + num(py(t)) + "\" x2=\"" + num(kLeft + pw_) + "\" y2=\"" +
           num(py(t)) + "\" stroke=\"#e3e6ea\"/>";
      s += "<text x=\"" + num(kLeft - 5) + "\" y=\"" + num(py(t) + 4) + "\" text-anchor=\"end\">" +
           tick_label(t, ystep) + "</text>\n";
    }
    if (!o_.x_label.empty())
      s += "<text x=\"" + num(kLeft + pw_ / 2) + "\" y=\"" + num(o_.height_px - 6) + "\" text-anchor=\"middle\">" +
           escape_xml(o_.x_label) + "</text>\n";
    if (!o_.y_label.empty())
      s += "<text transform=\"translate(14 " + num(kTop + ph_ / 2) + ") rotate(-90)\" text-anchor=\"middle\">" +
           escape_xml(o_.y_label) + "</text>\n";
    // No clip path: the ranges always cover the data, and ids would have to be unique per page.
    s += "<g class=\"data\">\n";
    return s;
  }

  std::string close(const std::vector<ChartSeries>& series, bool filled, bool no_data) const {
    std::string s = "</g>\n";
    if (no_data)
      s += "<text x=\"" + num(kLeft + pw_ / 2) + "\" y=\"" + num(kTop + ph_ / 2) +
           "\" text-anchor=\"middle\" fill=\"#888\">no data</text>\n";
    // Legend in one row between the title and the plot.
    double x = kLeft;
    s += "<g class=\"legend\">";
    for (const auto& se : series) {
      if (se.name.empty()) continue;
      if (filled)
        s += "<rect x=\"" + num(x) + "\" y=\"25\" width=\"14\" height=\"10\" fill=\"" + escape_xml(se.color) + "\"/>";
      else
        s += "<line x1=\"" + num(x) + "\" y1=\"30\" x2=\"" + num(x + 14) + "\" y2=\"30\" stroke=\"" +
             escape_xml(se.color) + "\" stroke-width=\"2\"" + (se.dashed ? " stroke-dasharray=\"4 3\"" : "") + "/>";
      s += "<text x=\"" + num(x + 18) + "\" y=\"34\">" + escape_xml(se.name) + "</text>";
      x += 30 + 6.5 * static_cast<double>(se.name.size());
    }
    s += "</g>\n</svg>\n";
    return s;
  }

 private:
  ChartOptions o_;
  double pw_, ph_, x0_ = 0, x1_ = 1, y0_ = 0, y1_ = 1;
  std::vector<double> xt_, yt_;
};

}  // namespace

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {0.0, 1.0};
  if (lo > hi) std::swap(lo, hi);
  if (hi - lo < 1e-12) {
    const double pad = std::max(std::abs(lo) * 0.1, 1e-3);
    lo -= pad;
    hi += pad;
  }
  target = std::max(target, 2);
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  std::vector<double> ticks;
  const double first = std::floor(lo / step + 1e-9) * step;
  for (double t = first; t <= hi + step * (1 - 1e-9) && ticks.size() < 1000; t += step)
    ticks.push_back(std::abs(t) < step * 1e-9 ? 0.0 : t);
  return ticks;
}

std::string escape_xml(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string line_chart_svg(const ChartOptions& options, const std::vector<ChartSeries>& series) {
  Range xr, yr;
  bool any = false;
  for (const auto& s : series) {
    SEAMESH_CHECK(s.x.size() == s.y.size(), "series '" + s.name + "' has x and y of different lengths");
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      xr.add(s.x[i]);
      yr.add(s.y[i]);
      any = true;
    }
  }
  Frame f(options, xr, yr);
  std::string out = f.open();
  for (const auto& s : series) {
    // A non-finite point ends one polyline and starts the next (a tracking gap).
    std::string pts;
    auto flush = [&] {
      if (!pts.empty())
        out += "<polyline fill=\"none\" stroke=\"" + escape_xml(s.color) + "\" stroke-width=\"1.5\"" +
               (s.dashed ? " stroke-dasharray=\"5 3\"" : "") + " points=\"" + pts + "\"/>\n";
      pts.clear();
    };
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        flush();
        continue;
      }
      if (!pts.empty()) pts += ' ';
      pts += num(f.px(s.x[i])) + "," + num(f.py(s.y[i]));
    }
    flush();
  }
  out += f.close(series, false, !any);
  return out;
}

std::string jet_color(double t) {
  t = std::isfinite(t) ? std::clamp(t, 0.0, 1.0) : 0.0;
  // Piecewise-linear jet: each channel a trapezoid over t.
  auto channel = [&](double centre) { return std::clamp(1.5 - std::abs(4.0 * t - centre), 0.0, 1.0); };
  char buf[8];
  std::snprintf(buf, sizeof(buf), "#%02x%02x%02x", static_cast<int>(std::lround(255 * channel(3.0))),
                static_cast<int>(std::lround(255 * channel(2.0))), static_cast<int>(std::lround(255 * channel(1.0))));
  return buf;
}

std::string colored_line_chart_svg(const ChartOptions& options, const std::vector<ChartSeries>& background,
                                   const ColoredSeries& c) {
  SEAMESH_CHECK(c.x.size() == c.y.size() && c.x.size() == c.value.size(),
                "coloured series '" + c.name + "' has x, y and value of different lengths");
  Range xr, yr, vr;
  bool any = false;
  for (const auto& s : background) {
    SEAMESH_CHECK(s.x.size() == s.y.size(), "series '" + s.name + "' has x and y of different lengths");
    for (size_t i = 0; i < s.x.size(); ++i)
      if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) {
        xr.add(s.x[i]);
        yr.add(s.y[i]);
        any = true;
      }
  }
  auto finite = [&](size_t i) { return std::isfinite(c.x[i]) && std::isfinite(c.y[i]) && std::isfinite(c.value[i]); };
  for (size_t i = 0; i < c.x.size(); ++i)
    if (finite(i)) {
      xr.add(c.x[i]);
      yr.add(c.y[i]);
      vr.add(c.value[i]);
      any = true;
    }
  Frame f(options, xr, yr);
  std::string out = f.open();
  for (const auto& s : background) {
    std::string pts;
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      pts += (pts.empty() ? "" : " ") + num(f.px(s.x[i])) + "," + num(f.py(s.y[i]));
    }
    if (!pts.empty())
      out += "<polyline fill=\"none\" stroke=\"" + escape_xml(s.color) + "\" stroke-width=\"1.2\"" +
             (s.dashed ? " stroke-dasharray=\"5 3\"" : "") + " points=\"" + pts + "\"/>\n";
  }
  const double vspan = vr.valid() ? std::max(vr.hi - vr.lo, 1e-12) : 1.0;
  for (size_t i = 0; i + 1 < c.x.size(); ++i) {
    if (!finite(i) || !finite(i + 1)) continue;
    const double t = (0.5 * (c.value[i] + c.value[i + 1]) - vr.lo) / vspan;
    out += "<line x1=\"" + num(f.px(c.x[i])) + "\" y1=\"" + num(f.py(c.y[i])) + "\" x2=\"" + num(f.px(c.x[i + 1])) +
           "\" y2=\"" + num(f.py(c.y[i + 1])) + "\" stroke=\"" + jet_color(t) + "\" stroke-width=\"2.5\"/>\n";
  }
  // The colour bar, right-aligned in the title row: ten steps from the smallest to the largest value.
  if (vr.valid()) {
    const double w = 8, x0 = options.width_px - kRight - 10 * w - 36;
    out += "<g class=\"colorbar\">";
    for (int k = 0; k < 10; ++k)
      out += "<rect x=\"" + num(x0 + k * w) + "\" y=\"6\" width=\"" + num(w) + "\" height=\"10\" fill=\"" +
             jet_color((k + 0.5) / 10.0) + "\"/>";
    char lo[32], hi[32];
    std::snprintf(lo, sizeof(lo), "%.3g", vr.lo);
    std::snprintf(hi, sizeof(hi), "%.3g", vr.hi);
    out += "<text x=\"" + num(x0 - 3) + "\" y=\"15\" text-anchor=\"end\">" + lo + "</text><text x=\"" +
           num(x0 + 10 * w + 3) + "\" y=\"15\">" + hi + "</text>";
    out += "</g>\n";
  }
  std::vector<ChartSeries> legend = background;
  if (!c.name.empty())
    legend.push_back(
        {c.name + (c.value_label.empty() ? "" : ", colour: " + c.value_label), jet_color(0.5), {}, {}});
  out += f.close(legend, false, !any);
  return out;
}

std::string stacked_area_svg(const ChartOptions& options, const std::vector<ChartSeries>& layers) {
  const size_t n = layers.empty() ? 0 : layers[0].x.size();
  for (const auto& l : layers)
    SEAMESH_CHECK(l.y.size() == n, "stacked layer '" + l.name + "' needs " + std::to_string(n) + " values");
  auto clean = [](double v) { return std::isfinite(v) && v > 0 ? v : 0.0; };
  std::vector<double> base(n, 0.0);
  std::vector<std::vector<double>> tops;
  for (const auto& l : layers) {
    std::vector<double> top(n);
    for (size_t i = 0; i < n; ++i) top[i] = base[i] + clean(l.y[i]);
    tops.push_back(top);
    base = top;
  }
  Range xr, yr;
  for (size_t i = 0; i < n; ++i) xr.add(layers[0].x[i]);
  yr.add(0);
  for (double v : base) yr.add(v);
  ChartOptions o = options;
  o.y_from_zero = true;
  Frame f(o, xr, yr);
  std::string out = f.open();
  std::vector<double> lower(n, 0.0);
  for (size_t k = 0; k < layers.size(); ++k) {
    std::string pts;
    for (size_t i = 0; i < n; ++i) pts += num(f.px(layers[0].x[i])) + "," + num(f.py(tops[k][i])) + " ";
    for (size_t i = n; i-- > 0;) pts += num(f.px(layers[0].x[i])) + "," + num(f.py(lower[i])) + " ";
    if (n > 0) {
      pts.pop_back();
      out += "<polygon fill=\"" + escape_xml(layers[k].color) + "\" fill-opacity=\"0.85\" stroke=\"none\" points=\"" +
             pts + "\"/>\n";
    }
    lower = tops[k];
  }
  out += f.close(layers, true, n == 0);
  return out;
}

}  // namespace seamesh
