#include "metrics/savgol.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "common/error.h"

namespace sgdrive {
namespace {

// Solves the small dense system m·u = b (m is (k×k), row-major) by Gaussian elimination with
// partial pivoting; m is the Gram matrix of a Vandermonde design, so it is symmetric positive
// definite whenever the window holds more samples than the polynomial has coefficients.
std::vector<double> solve(std::vector<double> m, std::vector<double> b) {
  const size_t k = b.size();
  for (size_t col = 0; col < k; ++col) {
    size_t pivot = col;
    for (size_t r = col + 1; r < k; ++r)
      if (std::abs(m[r * k + col]) > std::abs(m[pivot * k + col])) pivot = r;
    for (size_t c = 0; c < k; ++c) std::swap(m[col * k + c], m[pivot * k + c]);
    std::swap(b[col], b[pivot]);
    for (size_t r = col + 1; r < k; ++r) {
      const double f = m[r * k + col] / m[col * k + col];
      for (size_t c = col; c < k; ++c) m[r * k + c] -= f * m[col * k + c];
      b[r] -= f * b[col];
    }
  }
  std::vector<double> u(k);
  for (size_t r = k; r-- > 0;) {
    double sum = b[r];
    for (size_t c = r + 1; c < k; ++c) sum -= m[r * k + c] * u[c];
    u[r] = sum / m[r * k + r];
  }
  return u;
}

// e[r] = (d^deriv/dt^deriv t^r at t = at) / delta^deriv = r!/(r−deriv)! · at^(r−deriv) / delta^deriv:
// the deriv-th derivative of the polynomial Σ_r c_r t^r at `at` is Σ_r e[r]·c_r.
std::vector<double> derivative_basis(int order, double at, int deriv, double delta) {
  std::vector<double> e(size_t(order) + 1, 0.0);
  for (size_t r = deriv; r < e.size(); ++r) {
    double falling = 1;
    for (size_t i = 0; i < size_t(deriv); ++i) falling *= double(r - i);
    e[r] = falling * std::pow(at, double(r - deriv)) / std::pow(delta, deriv);
  }
  return e;
}

// Weights w with Σ_j w[j]·y_j = Σ_r e[r]·c_r, c the coefficients of the least-squares polynomial
// of degree e.size() − 1 through the samples (positions[j], y_j). This is scipy's minimum-norm
// lstsq of A·w = e with A[r][j] = positions[j]^r: w = Aᵀ(AAᵀ)⁻¹e.
std::vector<double> fit_weights(const std::vector<double>& positions, const std::vector<double>& e) {
  const size_t k = e.size();
  std::vector<std::vector<double>> powers(k, std::vector<double>(positions.size()));
  for (size_t j = 0; j < positions.size(); ++j) {
    double p = 1;
    for (size_t r = 0; r < k; ++r, p *= positions[j]) powers[r][j] = p;
  }
  std::vector<double> gram(k * k, 0.0);
  for (size_t r = 0; r < k; ++r)
    for (size_t c = 0; c < k; ++c)
      for (size_t j = 0; j < positions.size(); ++j) gram[r * k + c] += powers[r][j] * powers[c][j];
  const std::vector<double> u = solve(gram, e);
  std::vector<double> w(positions.size(), 0.0);
  for (size_t j = 0; j < positions.size(); ++j)
    for (size_t r = 0; r < k; ++r) w[j] += powers[r][j] * u[r];
  return w;
}

void check_arguments(int window, int polyorder, int deriv, double delta) {
  require(window >= 1, "savgol: window length {} must be positive", window);
  require(polyorder >= 0 && polyorder < window,
          "savgol: polyorder {} must be in [0, window length {})", polyorder, window);
  require(deriv >= 0, "savgol: deriv {} must be non-negative", deriv);
  require(std::isfinite(delta) && delta > 0, "savgol: delta {} must be positive", delta);
}

// Every weight savgol_filter needs for one window length, independent of the signal and of its
// length: the interior's, and for the edges the fit of a polynomial to the first / last `window`
// samples (positions relative to the window's middle, which changes nothing but the
// conditioning) and the derivative of each basis monomial at every edge sample. Fitting once per
// edge and evaluating the polynomial costs (order + 1)·(window + samples) products, not
// window·samples: for the scorer's window of 41 over 41 states, a sixth.
struct FilterWeights {
  std::vector<double> interior;
  std::vector<std::vector<double>> coefficients;  // coefficients[r]: weights of the fit's t^r coefficient
  std::vector<std::vector<double>> edge_basis;    // edge_basis[i]: derivative_basis at window sample i
};

FilterWeights filter_weights(int window, int polyorder, int deriv, double delta) {
  const size_t len = size_t(window), half = len / 2;
  const double middle = (len - 1) / 2.0;
  std::vector<double> positions(len);
  for (size_t j = 0; j < len; ++j) positions[j] = j - middle;
  FilterWeights f;
  f.interior = savgol_coeffs(window, polyorder, deriv, delta);
  for (int r = 0; r <= polyorder; ++r) {
    std::vector<double> unit(size_t(polyorder) + 1, 0.0);
    unit[size_t(r)] = 1;
    f.coefficients.push_back(fit_weights(positions, unit));
  }
  f.edge_basis.resize(len);
  for (size_t i = 0; i < len; ++i)
    if (i < half || i >= len - half) f.edge_basis[i] = derivative_basis(polyorder, double(i) - middle, deriv, delta);
  return f;
}

// The scorer filters a handful of configurations thousands of times: their weights are computed
// once per thread (the same values, so the same results).
const FilterWeights& cached_filter_weights(int window, int polyorder, int deriv, double delta) {
  thread_local std::map<std::tuple<int, int, int, double>, FilterWeights> cache;
  const auto key = std::make_tuple(window, polyorder, deriv, delta);
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, filter_weights(window, polyorder, deriv, delta)).first;
  return it->second;
}

double dot(const std::vector<double>& w, const std::vector<double>& x, size_t start) {
  double sum = 0;
  for (size_t j = 0; j < w.size(); ++j) sum += w[j] * x[start + j];
  return sum;
}

}  // namespace

std::vector<double> savgol_coeffs(int window, int polyorder, int deriv, double delta) {
  check_arguments(window, polyorder, deriv, delta);
  const double pos = window % 2 == 1 ? window / 2 : window / 2 - 0.5;
  std::vector<double> positions(window);
  for (int j = 0; j < window; ++j) positions[j] = j - pos;
  return fit_weights(positions, derivative_basis(polyorder, 0.0, deriv, delta));
}

std::vector<double> savgol_filter(const std::vector<double>& x, int window, int polyorder,
                                  int deriv, double delta) {
  require(!x.empty(), "savgol: empty signal");
  window = std::min<int>(window, int(x.size()));
  check_arguments(window, polyorder, deriv, delta);
  const FilterWeights& f = cached_filter_weights(window, polyorder, deriv, delta);
  const size_t n = x.size(), len = size_t(window), half = len / 2, lead = (len - 1) / 2;
  std::vector<double> y(n, 0.0);
  // Interior: every sample whose window lies inside the signal (the edges are overwritten below).
  for (size_t i = lead; i + len - lead <= n; ++i) y[i] = dot(f.interior, x, i - lead);
  // Edges: the polynomial fitted to the first / last window, evaluated at its edge samples.
  auto fit = [&](size_t start) {
    std::vector<double> c;
    for (const std::vector<double>& w : f.coefficients) c.push_back(dot(w, x, start));
    return c;
  };
  const std::vector<double> first = fit(0), last = fit(n - len);
  for (size_t i = 0; i < half; ++i) y[i] = dot(f.edge_basis[i], first, 0);
  for (size_t i = n - half; i < n; ++i) y[i] = dot(f.edge_basis[i - (n - len)], last, 0);
  return y;
}

}  // namespace sgdrive
