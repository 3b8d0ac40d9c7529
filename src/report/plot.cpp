#include "report/plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/atomic_file.h"
#include "common/config.h"
#include "common/error.h"
#include "report/draw.h"

namespace sgdrive {
namespace {

constexpr int kMinSize = 160, kMaxSize = 4096;
constexpr uint32_t kBackground = 0xffffff;
constexpr uint32_t kAxes = 0x505050;
constexpr uint32_t kGrid = 0xe5e5e5;
constexpr uint32_t kText = 0x262626;

// Text and margins relative to a 640 px wide plot, as the BEV figures scale theirs.
double ui_scale(const PlotOptions& o) { return std::max(0.8, o.width / 640.0); }

bool drawable(const PlotOptions& o, double x, double y) {
  return std::isfinite(x) && std::isfinite(y) && (!o.log_y || y > 0);
}

double axis_y(const PlotOptions& o, double y) { return o.log_y ? std::log10(y) : y; }

double nice_step(double span, int target) {
  double raw = span / std::max(target, 1), magnitude = std::pow(10, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0})
    if (raw <= m * magnitude * (1 + 1e-9)) return m * magnitude;
  return 10 * magnitude;
}

struct Range {
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  void add(double v) { lo = std::min(lo, v), hi = std::max(hi, v); }
  bool empty() const { return lo > hi; }
};

// A flat or empty range is opened to a unit around it, so the axis still has a scale.
Range opened(Range r) {
  if (r.empty()) return {0, 1};
  if (r.lo == r.hi) return {r.lo - 1, r.hi + 1};
  return r;
}

Range widened_to_ticks(Range r, bool log_y) {
  if (log_y) return {std::floor(r.lo), std::max(std::ceil(r.hi), std::floor(r.lo) + 1)};
  double step = nice_step(r.hi - r.lo, 5);
  return {std::floor(r.lo / step + 1e-9) * step, std::ceil(r.hi / step - 1e-9) * step};
}

void check(const std::vector<PlotSeries>& series, const PlotOptions& o) {
  require(o.width >= kMinSize && o.width <= kMaxSize && o.height >= kMinSize && o.height <= kMaxSize,
          "plot '{}': size {}x{} is out of range [{}, {}]", o.title, o.width, o.height, kMinSize, kMaxSize);
  require(o.smoothing >= 0 && o.smoothing < 1, "plot '{}': smoothing {} is not in [0, 1)", o.title, o.smoothing);
  for (const PlotSeries& s : series)
    require(s.x.size() == s.y.size(), "plot '{}': series '{}' has {} x and {} y values", o.title, s.label, s.x.size(),
            s.y.size());
}

// On a log axis the labelled decades are every k-th, so that at most 8 carry labels.
std::vector<double> y_ticks(const PlotFrame& f) {
  if (!f.log_y) return nice_ticks(f.y_lo, f.y_hi);
  double every = std::ceil((f.y_hi - f.y_lo) / 8);
  std::vector<double> ticks;
  for (double e = f.y_lo; e <= f.y_hi + 1e-9; e += every) ticks.push_back(e);
  return ticks;
}

void draw_axes(cairo_t* cr, const PlotFrame& f, const PlotOptions& o, double ui) {
  double font = 10 * ui, tick = 4 * ui;
  for (double x : nice_ticks(f.x_lo, f.x_hi)) {
    double px = f.px(x, 0).x;
    stroke(cr, {{px, f.top}, {px, f.bottom}}, kGrid, 1);
    std::string label = fmt::format("{:g}", x);
    draw_text(cr, label, px - text_width(cr, label, font) / 2, f.bottom + tick + font * 1.2, font, kText);
  }
  for (double y : y_ticks(f)) {
    double py = f.px(f.x_lo, f.log_y ? std::pow(10, y) : y).y;
    stroke(cr, {{f.left, py}, {f.right, py}}, kGrid, 1);
    std::string label = fmt::format("{:g}", f.log_y ? std::pow(10, y) : y);
    draw_text(cr, label, f.left - tick - 2 * ui - text_width(cr, label, font), py + font * 0.36, font, kText);
  }
  stroke(cr, {{f.left, f.top}, {f.right, f.top}, {f.right, f.bottom}, {f.left, f.bottom}, {f.left, f.top}}, kAxes,
         1.2 * ui);
}

void draw_labels(cairo_t* cr, const PlotFrame& f, const PlotOptions& o, double ui) {
  double font = 11 * ui;
  draw_text(cr, o.title, f.left, 20 * ui, 13 * ui, kText, true);
  draw_text(cr, o.x_label, (f.left + f.right - text_width(cr, o.x_label, font)) / 2, o.height - 8 * ui, font, kText);
  cairo_save(cr);
  cairo_translate(cr, 14 * ui, (f.top + f.bottom + text_width(cr, o.y_label, font)) / 2);
  cairo_rotate(cr, -M_PI / 2);
  draw_text(cr, o.y_label, 0, 0, font, kText);
  cairo_restore(cr);
}

// Runs of consecutive drawable points, so a NaN leaves a gap instead of a jump.
void draw_series(cairo_t* cr, const PlotFrame& f, const PlotOptions& o, const PlotSeries& s, uint32_t rgb, double ui) {
  std::vector<Vec2> run;
  auto flush = [&] {
    if (run.size() == 1) draw_dots(cr, run, rgb, 1.8 * ui);
    if (run.size() > 1) stroke(cr, run, rgb, 1.8 * ui);
    run.clear();
  };
  for (size_t i = 0; i < s.x.size(); ++i) {
    if (drawable(o, s.x[i], s.y[i]))
      run.push_back(f.px(s.x[i], s.y[i]));
    else
      flush();
  }
  flush();
}

// `rgb` mixed with white: the light line under a smoothed one.
uint32_t lightened(uint32_t rgb, double white) {
  uint32_t out = 0;
  for (int shift : {16, 8, 0}) {
    const double c = (rgb >> shift) & 0xff;
    out |= uint32_t(std::lround(c + (255 - c) * white)) << shift;
  }
  return out;
}

PlotSeries smoothed(const PlotSeries& s, const PlotOptions& o) {
  PlotSeries out = s;
  std::vector<double> axis(s.y.size());
  for (size_t i = 0; i < s.y.size(); ++i)
    axis[i] = drawable(o, s.x[i], s.y[i]) ? axis_y(o, s.y[i]) : std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> average = exponential_moving_average(axis, o.smoothing);
  for (size_t i = 0; i < s.y.size(); ++i) out.y[i] = o.log_y ? std::pow(10, average[i]) : average[i];
  return out;
}

}  // namespace

std::vector<double> exponential_moving_average(const std::vector<double>& values, double weight) {
  require(weight >= 0 && weight < 1, "smoothing weight {} is not in [0, 1)", weight);
  std::vector<double> out(values.size());
  double m = 0, debias = 1;
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      out[i] = values[i];
      continue;
    }
    m = weight * m + (1 - weight) * values[i];
    debias *= weight;
    out[i] = m / (1 - debias);
  }
  return out;
}

Vec2 PlotFrame::px(double x, double y) const {
  double v = log_y ? std::log10(y) : y;
  return {left + (x - x_lo) / (x_hi - x_lo) * (right - left), bottom - (v - y_lo) / (y_hi - y_lo) * (bottom - top)};
}

uint32_t series_color(size_t index) {
  static const uint32_t kTableau[] = {0x4e79a7, 0xf28e2b, 0xe15759, 0x76b7b2, 0x59a14f,
                                      0xedc948, 0xb07aa1, 0xff9da7, 0x9c755f, 0xbab0ac};
  return kTableau[index % 10];
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return {};
  double step = nice_step(hi - lo, target);
  std::vector<double> ticks;
  for (double k = std::ceil(lo / step - 1e-9); k * step <= hi + 1e-9 * step; ++k)
    ticks.push_back(std::abs(k) < 0.5 ? 0.0 : k * step);  // no "-0"
  return ticks;
}

PlotFrame plot_frame(const std::vector<PlotSeries>& series, const PlotOptions& options) {
  check(series, options);
  Range x, y;
  for (const PlotSeries& s : series)
    for (size_t i = 0; i < s.x.size(); ++i)
      if (drawable(options, s.x[i], s.y[i])) x.add(s.x[i]), y.add(axis_y(options, s.y[i]));
  Range xs = opened(x), ys = widened_to_ticks(opened(y), options.log_y);
  const double ui = ui_scale(options), w = options.width, h = options.height;
  return {66 * ui, 32 * ui, w - 18 * ui, h - 44 * ui, xs.lo, xs.hi, ys.lo, ys.hi, options.log_y};
}

Image plot_lines(const std::vector<PlotSeries>& series, const PlotOptions& options) {
  const PlotFrame f = plot_frame(series, options);
  const double ui = ui_scale(options);
  Canvas canvas(options.width, options.height, kBackground);
  cairo_t* cr = canvas.cr();
  draw_axes(cr, f, options, ui);
  draw_labels(cr, f, options, ui);
  cairo_save(cr);
  cairo_rectangle(cr, f.left, f.top, f.right - f.left, f.bottom - f.top);
  cairo_clip(cr);
  for (size_t i = 0; i < series.size(); ++i) {
    if (options.smoothing > 0) {
      draw_series(cr, f, options, series[i], lightened(series_color(i), 0.65), ui);
      draw_series(cr, f, options, smoothed(series[i], options), series_color(i), ui);
    } else {
      draw_series(cr, f, options, series[i], series_color(i), ui);
    }
  }
  cairo_restore(cr);
  // Bottom left inside the axes: where falling training curves leave room.
  std::vector<LegendEntry> entries;
  for (size_t i = 0; i < series.size(); ++i) entries.push_back({series[i].label, series_color(i), Swatch::line});
  if (!entries.empty()) draw_legend(cr, entries, f.left, f.bottom, f.right, ui);
  return canvas.to_image();
}

namespace {

// The value at "a.b.c", or null when a member is missing.
nlohmann::json member(const nlohmann::json& row, const std::string& key) {
  const nlohmann::json* node = &row;
  std::istringstream parts(key);
  for (std::string part; std::getline(parts, part, '.');) {
    if (!node->is_object() || !node->contains(part)) return nullptr;
    node = &(*node)[part];
  }
  return *node;
}

}  // namespace

std::vector<PlotSeries> read_jsonl_series(const std::string& path, const std::vector<std::string>& keys) {
  std::vector<PlotSeries> series;
  for (const std::string& key : keys) series.push_back({key, {}, {}});
  std::istringstream lines(read_file(path));
  int number = 0;
  for (std::string line; std::getline(lines, line);) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const nlohmann::json row = parse_json(line, fmt::format("{}:{}", path, number));
    require(row.is_object(), "{}:{}: not a JSON object", path, number);
    require(row.contains("step") && row["step"].is_number(), "{}:{}: no numeric 'step'", path, number);
    for (PlotSeries& s : series) {
      const nlohmann::json value = member(row, s.label);
      if (value.is_null()) continue;
      require(value.is_number(), "{}:{}: '{}' is not a number ({})", path, number, s.label, value.type_name());
      s.x.push_back(row["step"].get<double>());
      s.y.push_back(value.get<double>());
    }
  }
  return series;
}

}  // namespace sgdrive
