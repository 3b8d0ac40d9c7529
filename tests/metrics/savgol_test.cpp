#include "metrics/savgol.h"

#include <gtest/gtest.h>

#include "common/error.h"

namespace sgdrive {
namespace {

// p(t) = 1.5 − 2t + 0.75t², sampled at t = i·delta.
double quadratic(double t) { return 1.5 - 2 * t + 0.75 * t * t; }
double quadratic_slope(double t) { return -2 + 1.5 * t; }
constexpr double kCurvature = 1.5;  // p''

std::vector<double> sampled(int n, double delta) {
  std::vector<double> x(n);
  for (int i = 0; i < n; ++i) x[i] = quadratic(i * delta);
  return x;
}

TEST(SavgolCoeffs, TextbookWindowFivePolyTwo) {
  const std::vector<double> expected = {-3, 12, 17, 12, -3};
  const std::vector<double> c = savgol_coeffs(5, 2);
  ASSERT_EQ(c.size(), 5u);
  for (int j = 0; j < 5; ++j) EXPECT_NEAR(c[j], expected[j] / 35, 1e-14);
}

TEST(SavgolCoeffs, TextbookFirstDerivativeInIncreasingPositionOrder) {
  const std::vector<double> c = savgol_coeffs(5, 2, 1, 0.5);
  for (int j = 0; j < 5; ++j) EXPECT_NEAR(c[j], (j - 2) / 10.0 / 0.5, 1e-14);
}

TEST(SavgolCoeffs, EvenWindowIsCentredBetweenTheMiddleSamples) {
  // A quadratic through 4 points at ±0.5, ±1.5 evaluated at 0: the midpoint rule (−1, 9, 9, −1)/16.
  const std::vector<double> c = savgol_coeffs(4, 2);
  const std::vector<double> expected = {-1, 9, 9, -1};
  for (int j = 0; j < 4; ++j) EXPECT_NEAR(c[j], expected[j] / 16, 1e-14);
}

TEST(SavgolFilter, QuadraticReproducedWithDerivativesForOddWindows) {
  const double delta = 0.1;
  const std::vector<double> x = sampled(41, delta);
  for (int window : {3, 5, 7, 15, 41}) {
    const auto value = savgol_filter(x, window, 2);
    const auto slope = savgol_filter(x, window, 2, 1, delta);
    const auto curvature = savgol_filter(x, window, 2, 2, delta);
    for (int i = 0; i < 41; ++i) {
      EXPECT_NEAR(value[i], quadratic(i * delta), 1e-10) << window << " " << i;
      EXPECT_NEAR(slope[i], quadratic_slope(i * delta), 1e-8) << window << " " << i;
      EXPECT_NEAR(curvature[i], kCurvature, 1e-6) << window << " " << i;
    }
  }
}

TEST(SavgolFilter, EvenWindowEdgesExactAndInteriorHalfASampleLate) {
  // scipy's convolve1d aligns an even window so that output i is the fit at i + 0.5; the
  // "interp" edges (first/last 4 samples) are fits evaluated at the samples themselves.
  const std::vector<double> x = sampled(41, 1.0);
  const auto y = savgol_filter(x, 8, 2);
  for (int i = 0; i < 41; ++i) {
    const bool edge = i < 4 || i >= 37;
    EXPECT_NEAR(y[i], quadratic(edge ? i : i + 0.5), 1e-9) << i;
  }
}

TEST(SavgolFilter, InteriorIsTheTextbookConvolution) {
  std::vector<double> impulse(21, 0.0);
  impulse[10] = 1;
  const auto slope = savgol_filter(impulse, 5, 2, 1);
  EXPECT_NEAR(slope[8], 0.2, 1e-14);   // the spike lies ahead: rising
  EXPECT_NEAR(slope[9], 0.1, 1e-14);
  EXPECT_NEAR(slope[10], 0.0, 1e-14);
  EXPECT_NEAR(slope[12], -0.2, 1e-14);
  EXPECT_NEAR(slope[13], 0.0, 1e-14);
  const auto smooth = savgol_filter(impulse, 5, 2);
  EXPECT_NEAR(smooth[8], -3 / 35.0, 1e-14);
  EXPECT_NEAR(smooth[10], 17 / 35.0, 1e-14);
}

// scipy 1.10's savgol_filter(x, window, polyorder, deriv, delta) (mode "interp") on a signal no
// polynomial fits, x_i = sin(0.37 i) + 0.02 i² − 0.5 cos(1.3 i), i = 0..40, at samples 0, 3, 20,
// 38 and 40: interior and both edges.
TEST(SavgolFilter, MatchesScipyOnARoughSignal) {
  std::vector<double> x;
  for (int i = 0; i < 41; ++i) x.push_back(std::sin(0.37 * i) + 0.02 * i * i - 0.5 * std::cos(1.3 * i));
  struct Case {
    int window, polyorder, deriv;
    double delta;
    std::vector<double> expected;
  };
  const Case cases[] = {
      {41, 2, 0, 1.0, {0.6307139738349492, 0.5918091938845768, 7.830461743285619, 29.31621494425401, 32.5810635577221}},
      {41, 2, 1, 0.1, {-0.7878396265215772, 0.5284744268524277, 7.987587395971987, 15.885471716215816, 16.763014418465154}},
      {8, 2, 0, 1.0, {-0.24497324352753072, 1.0599991020706203, 9.352573330427912, 29.853707233699485, 32.598477579996725}},
      {15, 2, 1, 0.1, {2.1250797280940037, 1.878092580715029, 8.832889234329002, 18.00609426553993, 19.42110968722047}},
      {5, 3, 2, 0.1, {38.72965007555714, -38.57128081760562, 19.858849956698776, 18.637291662635278, 125.36419724502366}},
  };
  for (const Case& c : cases) {
    const std::vector<double> y = savgol_filter(x, c.window, c.polyorder, c.deriv, c.delta);
    const int samples[] = {0, 3, 20, 38, 40};
    for (int k = 0; k < 5; ++k)
      EXPECT_NEAR(y[samples[k]], c.expected[k], 1e-11 * (1 + std::abs(c.expected[k])))
          << c.window << "/" << c.polyorder << "/" << c.deriv << " at " << samples[k];
  }
}

TEST(SavgolFilter, WindowClippedToShortSignals) {
  // Window 41 on 4 samples = the least-squares line through all of them: y = −0.2 + 0.8 t.
  const auto y = savgol_filter({0, 1, 0, 3}, 41, 1);
  const std::vector<double> expected = {-0.2, 0.6, 1.4, 2.2};
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(y[i], expected[i], 1e-12);
}

TEST(SavgolFilter, RejectsBadArguments) {
  EXPECT_THROW(savgol_filter({1, 2, 3}, 5, 3), Error);  // polyorder ≥ clipped window
  EXPECT_THROW(savgol_filter({}, 5, 2), Error);
  EXPECT_THROW(savgol_filter({1, 2, 3, 4, 5}, 5, 2, 1, 0.0), Error);
  EXPECT_THROW(savgol_coeffs(5, 2, -1), Error);
}

}  // namespace
}  // namespace sgdrive
