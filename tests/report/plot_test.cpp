#include "report/plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>

#include "common/error.h"

namespace sgdrive {
namespace {

// Each channel within `tolerance` of the colour: line pixels are antialiased at their edges.
bool near_colour(const Image& image, int x, int y, uint32_t rgb, int tolerance) {
  const uint8_t* p = image.at(x, y);
  for (int c = 0; c < 3; ++c)
    if (std::abs(int(p[c]) - int((rgb >> (16 - 8 * c)) & 0xff)) > tolerance) return false;
  return true;
}

// Whether the column x holds the colour within ±2 px of y.
bool colour_near(const Image& image, Vec2 px, uint32_t rgb) {
  for (int y = int(px.y) - 2; y <= int(px.y) + 2; ++y)
    if (near_colour(image, int(px.x), y, rgb, 40)) return true;
  return false;
}

PlotSeries flat(const std::string& label, double y) {
  PlotSeries s{label, {}, {}};
  for (int x = 0; x <= 10; ++x) s.x.push_back(x), s.y.push_back(y);
  return s;
}

TEST(NiceTicks, OneTwoFiveSteps) {
  std::vector<double> t = nice_ticks(0, 1);
  ASSERT_EQ(t.size(), 6u);
  for (int k = 0; k <= 5; ++k) EXPECT_NEAR(t[k], 0.2 * k, 1e-12);
  EXPECT_EQ(nice_ticks(0, 10), (std::vector<double>{0, 2, 4, 6, 8, 10}));
  EXPECT_EQ(nice_ticks(3, 97), (std::vector<double>{20, 40, 60, 80}));  // step 20 (94 / 5 = 18.8)
  EXPECT_EQ(nice_ticks(-5, 5), (std::vector<double>{-4, -2, 0, 2, 4}));
  EXPECT_TRUE(nice_ticks(1, 1).empty());
}

TEST(PlotFrame, MarginsAndRangesWidenedToTicks) {
  PlotFrame f = plot_frame({flat("a", 0.25), flat("b", 0.75)}, {});
  // 640 × 400: margins 66 left, 18 right, 32 top, 44 bottom.
  EXPECT_DOUBLE_EQ(f.left, 66);
  EXPECT_DOUBLE_EQ(f.right, 622);
  EXPECT_DOUBLE_EQ(f.top, 32);
  EXPECT_DOUBLE_EQ(f.bottom, 356);
  EXPECT_DOUBLE_EQ(f.x_lo, 0);
  EXPECT_DOUBLE_EQ(f.x_hi, 10);
  EXPECT_NEAR(f.y_lo, 0.2, 1e-12);  // step 0.1 for a 0.5 span
  EXPECT_NEAR(f.y_hi, 0.8, 1e-12);
  Vec2 p = f.px(5, 0.5);
  EXPECT_NEAR(p.x, 344, 1e-9);
  EXPECT_NEAR(p.y, 194, 1e-9);
}

TEST(PlotLines, SeriesDrawnWhereTheFrameMapsThem) {
  std::vector<PlotSeries> series{flat("a", 0.25), flat("b", 0.75)};
  Image image = plot_lines(series, {"losses", "step", "loss", false, 640, 400});
  EXPECT_EQ(image.width, 640);
  EXPECT_EQ(image.height, 400);
  PlotFrame f = plot_frame(series, {});
  // y = 0.25 lies at 356 − 324/12 = 329 px, y = 0.75 at 356 − 324·11/12 = 59 px.
  EXPECT_TRUE(colour_near(image, f.px(8, 0.25), series_color(0)));
  EXPECT_TRUE(colour_near(image, f.px(8, 0.75), series_color(1)));
  EXPECT_FALSE(colour_near(image, f.px(8, 0.75), series_color(0)));
  EXPECT_FALSE(colour_near(image, f.px(8, 0.5), series_color(0)));
}

TEST(PlotLines, LogAxisSpansWholeDecadesAndSkipsNonPositive) {
  PlotSeries s{"loss", {0, 1, 2, 3}, {1, 10, 100, 0}};
  PlotOptions o;
  o.log_y = true;
  PlotFrame f = plot_frame({s}, o);
  EXPECT_EQ(f.y_lo, 0);
  EXPECT_EQ(f.y_hi, 2);
  EXPECT_EQ(f.x_hi, 2);                   // the y = 0 point is not drawn, so not in the range
  EXPECT_NEAR(f.px(1, 10).y, 194, 1e-9);  // the middle of 32–356
  Image image = plot_lines({s}, o);
  EXPECT_TRUE(colour_near(image, f.px(1, 10), series_color(0)));
  EXPECT_TRUE(colour_near(image, f.px(1.5, std::pow(10, 1.5)), series_color(0)));
}

TEST(PlotLines, BadInputIsAnError) {
  EXPECT_THROW(plot_lines({{"a", {0, 1}, {1}}}, {}), Error);
  PlotOptions tiny;
  tiny.width = 10;
  EXPECT_THROW(plot_lines({}, tiny), Error);
  EXPECT_NO_THROW(plot_lines({}, {}));  // no data: empty axes
}

TEST(ExponentialMovingAverage, BiasCorrectedAndPassingOverGaps) {
  // w = 0.5: m = 0.5, 1.75 → 0.5 / 0.5 = 1, 1.75 / 0.75 = 7/3; the NaN is skipped, then
  // m = 0.5·1.75 + 0.5·5 = 3.375 over 1 − 0.125.
  const double nan = std::nan("");
  const std::vector<double> out = exponential_moving_average({1, 3, nan, 5}, 0.5);
  EXPECT_DOUBLE_EQ(out[0], 1);
  EXPECT_DOUBLE_EQ(out[1], 7.0 / 3);
  EXPECT_TRUE(std::isnan(out[2]));
  EXPECT_DOUBLE_EQ(out[3], 3.375 / 0.875);
  EXPECT_EQ(exponential_moving_average({2, 4}, 0), (std::vector<double>{2, 4}));  // no smoothing
  EXPECT_THROW(exponential_moving_average({1}, 1), Error);
}

// A series alternating 0.2 / 0.8 drawn smoothed: the average (about 0.5 at the end) in the full
// colour, the raw zigzag in a light one.
TEST(PlotLines, SmoothedSeriesOverTheirRawValuesInALightLine) {
  PlotSeries zigzag{"loss", {}, {}};
  for (int x = 0; x <= 200; ++x) zigzag.x.push_back(x), zigzag.y.push_back(x % 2 ? 0.8 : 0.2);
  PlotOptions o;
  o.smoothing = 0.95;
  const Image image = plot_lines({zigzag}, o);
  const PlotFrame f = plot_frame({zigzag}, o);
  const std::vector<double> average = exponential_moving_average(zigzag.y, 0.95);
  EXPECT_NEAR(average.back(), 0.5, 0.02);
  EXPECT_TRUE(colour_near(image, f.px(190, average[190]), series_color(0)));
  // Far from the average only the light raw line: never the full colour there.
  EXPECT_FALSE(near_colour(image, int(f.px(190.5, 0.25).x), int(f.px(190.5, 0.25).y), series_color(0), 40));
  o.smoothing = 1;
  EXPECT_THROW(plot_lines({zigzag}, o), Error);
}

std::string write_temp(const std::string& name, const std::string& text) {
  std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(ReadJsonlSeries, SeriesPerKeyWithNestedEvalRows) {
  std::string path = write_temp("log.jsonl",
                                "{\"step\": 1, \"lr\": 0.1, \"loss\": 2.0}\n"
                                "{\"step\": 2, \"loss\": 1.5, \"occ\": null}\n"
                                "\n"
                                "{\"step\": 2, \"eval\": {\"loss\": 1.7}}\n"
                                "{\"step\": 4, \"loss\": 1.25}\n");
  std::vector<PlotSeries> s = read_jsonl_series(path, {"loss", "eval.loss", "occ"});
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].label, "loss");
  EXPECT_EQ(s[0].x, (std::vector<double>{1, 2, 4}));
  EXPECT_EQ(s[0].y, (std::vector<double>{2.0, 1.5, 1.25}));
  EXPECT_EQ(s[1].x, (std::vector<double>{2}));
  EXPECT_EQ(s[1].y, (std::vector<double>{1.7}));
  EXPECT_TRUE(s[2].x.empty());
}

TEST(ReadJsonlSeries, MalformedLinesNameFileAndLine) {
  auto message = [](const std::string& path) {
    try {
      read_jsonl_series(path, {"loss"});
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string truncated = write_temp("truncated.jsonl", "{\"step\": 1, \"loss\": 2}\n{\"step\": 2, \"lo");
  EXPECT_NE(message(truncated).find("truncated.jsonl:2"), std::string::npos) << message(truncated);
  std::string no_step = write_temp("no_step.jsonl", "{\"loss\": 2}\n");
  EXPECT_NE(message(no_step).find("no_step.jsonl:1"), std::string::npos) << message(no_step);
  std::string text = write_temp("text.jsonl", "{\"step\": 1, \"loss\": \"high\"}\n");
  EXPECT_NE(message(text).find("text.jsonl:1"), std::string::npos) << message(text);
  EXPECT_THROW(read_jsonl_series(::testing::TempDir() + "/missing.jsonl", {"loss"}), Error);
}

}  // namespace
}  // namespace sgdrive
