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
