// write_metric_plots: one small line plot per metric, models in the same colour everywhere.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "render/canvas.h"
#include "output/output.h"
#include "render/render.h"

namespace dmcf::render {

namespace {

constexpr int kCellW = 360, kCellH = 240, kLegendH = 28, kColumns = 3;
constexpr double kLeft = 58, kRight = 14, kTop = 26, kBottom = 34, kFont = 11;

const Rgb kCurveColours[] = {{0.12, 0.47, 0.71}, {0.89, 0.35, 0.13}, {0.17, 0.63, 0.17}, {0.58, 0.40, 0.74},
                             {0.55, 0.34, 0.29}, {0.84, 0.15, 0.16}, {0.09, 0.75, 0.81}, {0.50, 0.50, 0.50}};

struct Axis {
  double lo = 0, hi = 1;
  bool log = false;
  std::vector<double> ticks;
  double map(double v, double p0, double p1) const {  // value -> pixel, p0 at lo
    const double f = log ? (std::log10(v) - std::log10(lo)) / (std::log10(hi) - std::log10(lo)) : (v - lo) / (hi - lo);
    return p0 + f * (p1 - p0);
  }
};

// About five ticks at 1, 2 or 5 times a power of ten; the range grows to whole ticks.
Axis linear_axis(double lo, double hi) {
  if (!(hi > lo)) {
    const double pad = lo != 0 ? 0.1 * std::fabs(lo) : 1.0;
    lo -= pad, hi += pad;
  }
  const double raw = (hi - lo) / 5, p = std::pow(10, std::floor(std::log10(raw)));
  const double step = raw / p < 1.5 ? p : raw / p < 3.5 ? 2 * p : raw / p < 7.5 ? 5 * p : 10 * p;
  Axis a;
  a.lo = std::floor(lo / step + 1e-9) * step;
  a.hi = std::ceil(hi / step - 1e-9) * step;
  for (double t = a.lo; t <= a.hi + 0.5 * step; t += step) a.ticks.push_back(std::fabs(t) < 1e-12 * step ? 0.0 : t);
  return a;
}

Axis log_axis(double lo, double hi) {
  Axis a;
  a.log = true;
  const int d0 = int(std::floor(std::log10(lo))), d1 = int(std::ceil(std::log10(hi)));
  a.lo = std::pow(10.0, d0);
  a.hi = std::pow(10.0, std::max(d1, d0 + 1));
  const int every = std::max(1, (d1 - d0 + 5) / 6);
  for (int d = d0; d <= std::max(d1, d0 + 1); d += every) a.ticks.push_back(std::pow(10.0, d));
  return a;
}

Axis value_axis(const MetricPlot& plot) {
  double lo = INFINITY, hi = -INFINITY;
  bool positive = true;
  for (const auto& c : plot.curves)
    for (double v : c.values) {
      if (!std::isfinite(v)) continue;
      lo = std::min(lo, v), hi = std::max(hi, v);
      positive = positive && v > 0;
    }
  if (!(lo <= hi)) return linear_axis(0, 1);
  if (positive && hi / lo > 1e3) return log_axis(lo, hi);
  return linear_axis(lo, hi);
}

std::vector<std::string> labels_of(const std::vector<MetricPlot>& plots) {
  std::vector<std::string> labels;
  for (const auto& p : plots)
    for (const auto& c : p.curves)
      if (std::find(labels.begin(), labels.end(), c.label) == labels.end()) labels.push_back(c.label);
  return labels;
}

const Rgb& colour_of(const std::vector<std::string>& labels, const std::string& label) {
  const auto i = std::size_t(std::find(labels.begin(), labels.end(), label) - labels.begin());
  return kCurveColours[i % (sizeof kCurveColours / sizeof kCurveColours[0])];
}

void draw_legend(cairo_t* cr, const std::vector<std::string>& labels) {
  double x = 12;
  for (const auto& l : labels) {
    set_colour(cr, colour_of(labels, l));
    cairo_rectangle(cr, x, kLegendH / 2.0 - 2, 18, 4);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    draw_text(cr, x + 24, kLegendH / 2.0, l, kFont + 1, 0, 0.5);
    cairo_text_extents_t te;
    cairo_text_extents(cr, l.c_str(), &te);
    x += 24 + te.x_advance + 20;
  }
}

void draw_plot(cairo_t* cr, const MetricPlot& plot, const std::vector<std::string>& labels, double ox, double oy) {
  const double x0 = ox + kLeft, x1 = ox + kCellW - kRight, y0 = oy + kCellH - kBottom, y1 = oy + kTop;
  std::size_t frames = 0;
  for (const auto& c : plot.curves) frames = std::max(frames, c.values.size());
  const Axis xa = linear_axis(0, double(frames > 1 ? frames - 1 : 1));
  const Axis ya = value_axis(plot);

  cairo_set_source_rgb(cr, 0, 0, 0);
  draw_text(cr, 0.5 * (x0 + x1), oy + kTop / 2, plot.metric, kFont + 1, 0.5, 0.5);
  cairo_set_line_width(cr, 1);
  for (double t : ya.ticks) {
    const double y = std::round(ya.map(t, y0, y1)) + 0.5;
    cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
    cairo_move_to(cr, x0, y), cairo_line_to(cr, x1, y), cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    draw_text(cr, x0 - 4, y, format_number(t), kFont, 1, 0.5);
  }
  for (double t : xa.ticks) {
    const double x = std::round(xa.map(t, x0, x1)) + 0.5;
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, x, y0), cairo_line_to(cr, x, y0 + 4), cairo_stroke(cr);
    draw_text(cr, x, y0 + 5, format_number(t), kFont, 0.5, 0);
  }
  draw_text(cr, 0.5 * (x0 + x1), oy + kCellH - 2, "frame", kFont, 0.5, 1);
  cairo_rectangle(cr, x0 + 0.5, y1 + 0.5, x1 - x0 - 1, y0 - y1 - 1);
  cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
  cairo_stroke(cr);

  cairo_save(cr);
  cairo_rectangle(cr, x0, y1, x1 - x0, y0 - y1);
  cairo_clip(cr);
  cairo_set_line_width(cr, 1.5);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  for (const auto& c : plot.curves) {
    set_colour(cr, colour_of(labels, c.label));
    bool open = false;
    for (std::size_t i = 0; i < c.values.size(); ++i) {
      const double v = c.values[i];
      if (!std::isfinite(v) || (ya.log && v <= 0)) {
        open = false;
        continue;
      }
      const double x = xa.map(double(i), x0, x1), y = ya.map(v, y0, y1);
      if (open) cairo_line_to(cr, x, y);
      else cairo_move_to(cr, x, y);
      open = true;
    }
    cairo_stroke(cr);
    if (c.values.size() == 1 && std::isfinite(c.values[0])) {  // a lone point has no line to show it
      cairo_arc(cr, xa.map(0, x0, x1), ya.map(c.values[0], y0, y1), 2.5, 0, 2 * M_PI);
      cairo_fill(cr);
    }
  }
  cairo_restore(cr);
}

}  // namespace

std::array<int, 2> metric_plot_size(std::size_t n_plots) {
  const std::size_t cols = std::min<std::size_t>(std::max<std::size_t>(n_plots, 1), kColumns);
  const std::size_t rows = (std::max<std::size_t>(n_plots, 1) + kColumns - 1) / kColumns;
  return {int(cols) * kCellW, kLegendH + int(rows) * kCellH};
}

void write_metric_plots(const std::vector<MetricPlot>& plots, const std::string& png_path) {
  if (plots.empty()) throw std::runtime_error("metric plots '" + png_path + "': no metrics to plot");
  if (extension_of(png_path) != ".png")
    throw std::runtime_error("metric plots '" + png_path + "': expected a .png file name, found extension '" +
                             extension_of(png_path) + "'");
  const auto size = metric_plot_size(plots.size());
  Canvas canvas(size[0], size[1]);
  cairo_t* cr = canvas.cr.get();
  const auto labels = labels_of(plots);
  draw_legend(cr, labels);
  for (std::size_t i = 0; i < plots.size(); ++i)
    draw_plot(cr, plots[i], labels, double(i % kColumns) * kCellW, kLegendH + double(i / kColumns) * kCellH);
  output::write_file(png_path, [&](const std::filesystem::path& tmp) { write_png(canvas, tmp.string(), png_path); });
}

}  // namespace dmcf::render
