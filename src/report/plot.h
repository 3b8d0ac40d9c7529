// Line plots for run reports (training curves): named series on a linear or log-y axis,
// with ticks, grid, axis labels and a legend; and the series of a training log.jsonl.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/image.h"
#include "geometry/se2.h"

namespace sgdrive {

struct PlotSeries {
  std::string label;
  std::vector<double> x, y;  // the same length; non-finite points (and y <= 0 on a log axis) leave a gap
};

struct PlotOptions {
  std::string title, x_label, y_label;
  bool log_y = false;
  int width = 640, height = 400;
  // In [0, 1): > 0 draws each series as its exponential moving average with this weight
  // (exponential_moving_average; on a log axis of the logarithms), over the raw values in a light
  // line of the same hue. Noisy training curves read better so (TensorBoard's smoothing).
  double smoothing = 0;
};

// The bias-corrected exponential moving average (TensorBoard's smoothing): m_i = w·m_{i-1} +
// (1 − w)·v_i from m = 0, divided by 1 − w^(i+1). Non-finite values are passed over (they stay
// non-finite) and do not enter the average.
std::vector<double> exponential_moving_average(const std::vector<double>& values, double weight);

// Where the data lands: the axes box in pixels and the data ranges it spans (y in log10 units
// on a log axis). x spans the data; y is widened to whole ticks (whole decades on a log axis).
struct PlotFrame {
  double left, top, right, bottom;
  double x_lo, x_hi, y_lo, y_hi;
  bool log_y;
  Vec2 px(double x, double y) const;
};

// Series i is drawn in series_color(i) (the Tableau 10 hues, cycling).
uint32_t series_color(size_t index);

// Ticks at a 1-2-5 step chosen for about `target` intervals, the multiples of it within [lo, hi].
std::vector<double> nice_ticks(double lo, double hi, int target = 5);

// Sizes outside [160, 4096] or series whose x and y differ in length are an Error.
PlotFrame plot_frame(const std::vector<PlotSeries>& series, const PlotOptions& options);
Image plot_lines(const std::vector<PlotSeries>& series, const PlotOptions& options);

// One series per key, in the order given, labelled by the key, x = the row's "step", y = the
// key's number; "a.b" reads member b of the object a (the trainer's {"step", "eval": {...}} rows).
// Rows without the key (or with null) are skipped. A line that is not a JSON object, a row without
// a numeric step, or a key holding a non-number is an Error naming the file and line.
std::vector<PlotSeries> read_jsonl_series(const std::string& path, const std::vector<std::string>& keys);

}  // namespace sgdrive
