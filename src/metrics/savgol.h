// scipy.signal.savgol_filter / savgol_coeffs, reproduced for NAVSIM's comfort metrics
// (docs/reference/navsim.md §5 C). Only what the scorer uses: 1-D signals and the default mode "interp".
#pragma once

#include <vector>

namespace sgdrive {

// savgol_coeffs(window, polyorder, deriv, delta, use="dot"): weights w such that the fit's
// deriv-th derivative at the window's centre is Σ_j w[j]·x[j], sample j sitting at j − pos with
// pos = window//2 (odd) or window/2 − 0.5 (even; scipy's half-sample centre). scipy's use="conv"
// coefficients are these reversed.
std::vector<double> savgol_coeffs(int window, int polyorder, int deriv = 0, double delta = 1.0);

// savgol_filter(x, min(window, n), polyorder, deriv, delta, mode="interp"). Interior samples by
// convolution as scipy.ndimage.convolve1d aligns it: output i uses x[i − (window−1)//2 + j], so an
// even window evaluates the fit half a sample after i (scipy's behaviour, kept on purpose). The
// first and last window//2 samples come from a polyorder fit to the first / last window samples.
// Throws Error unless 0 ≤ deriv, polyorder < min(window, n), delta > 0 and x is non-empty.
std::vector<double> savgol_filter(const std::vector<double>& x, int window, int polyorder,
                                  int deriv = 0, double delta = 1.0);

}  // namespace sgdrive
