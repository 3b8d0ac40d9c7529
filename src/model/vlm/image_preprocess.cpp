#include "model/vlm/image_preprocess.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "common/error.h"

namespace sgdrive::vlm {
namespace {

// PIL Resample.c: coefficients in fixed point with 32 - 8 - 2 fractional bits (8 bits of result,
// 2 bits of headroom because cubic weights can sum past 1 on the way).
constexpr int kPrecisionBits = 32 - 8 - 2;

// Keys cubic convolution with a = -0.5 (PIL's BICUBIC filter; its support is 2).
double bicubic_filter(double x) {
  constexpr double a = -0.5;
  x = std::abs(x);
  if (x < 1.0) return ((a + 2.0) * x - (a + 3.0)) * x * x + 1;
  if (x < 2.0) return (((x - 5) * x + 8) * x - 4) * a;
  return 0.0;
}

// The input window of one output pixel: its first input index and fixed-point weights.
struct Window {
  int first = 0;
  std::vector<int32_t> weights;
};

// PIL's precompute_coeffs + normalize_coeffs_8bpc, with the same operation order so that the
// doubles, and so the rounded weights, come out identical.
std::vector<Window> resample_windows(int in_size, int out_size) {
  const double scale = static_cast<double>(in_size) / out_size;
  const double filterscale = std::max(scale, 1.0);  // widen the filter only when downscaling
  const double support = 2.0 * filterscale;
  const double ss = 1.0 / filterscale;
  std::vector<Window> windows(out_size);
  for (int xx = 0; xx < out_size; ++xx) {
    const double center = (xx + 0.5) * scale;
    const int xmin = std::max(static_cast<int>(center - support + 0.5), 0);
    const int xmax = std::min(static_cast<int>(center + support + 0.5), in_size);
    std::vector<double> w;
    double sum = 0.0;
    for (int x = xmin; x < xmax; ++x) {
      w.push_back(bicubic_filter((x - center + 0.5) * ss));
      sum += w.back();
    }
    Window& window = windows[xx];
    window.first = xmin;
    for (double k : w) {
      if (sum != 0.0) k /= sum;
      const double fixed = k * (1 << kPrecisionBits);
      window.weights.push_back(static_cast<int32_t>(k < 0 ? -0.5 + fixed : 0.5 + fixed));
    }
  }
  return windows;
}

uint8_t clip8(int64_t sum) { return static_cast<uint8_t>(std::clamp<int64_t>(sum >> kPrecisionBits, 0, 255)); }

// One pass of the separable filter along x (`along_x`) or y; the result is rounded to uint8.
Image resample_pass(const Image& in, int out_size, bool along_x) {
  const int in_size = along_x ? in.width : in.height;
  const std::vector<Window> windows = resample_windows(in_size, out_size);
  Image out(along_x ? out_size : in.width, along_x ? in.height : out_size, in.channels);
  const int channels = in.channels;
  for (int y = 0; y < out.height; ++y) {
    for (int x = 0; x < out.width; ++x) {
      const Window& window = windows[along_x ? x : y];
      for (int c = 0; c < channels; ++c) {
        int64_t sum = int64_t{1} << (kPrecisionBits - 1);  // +0.5: round to nearest
        for (size_t i = 0; i < window.weights.size(); ++i) {
          const int at = window.first + static_cast<int>(i);
          const uint8_t* pixel = along_x ? in.at(at, y) : in.at(x, at);
          sum += int64_t{pixel[c]} * window.weights[i];
        }
        out.at(x, y)[c] = clip8(sum);
      }
    }
  }
  return out;
}

Image to_rgb(const Image& image) {
  if (image.channels == 3) return image;
  require(image.channels == 1 || image.channels == 4, "image with {} channels cannot be converted to RGB",
          image.channels);
  Image rgb(image.width, image.height, 3);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      for (int c = 0; c < 3; ++c)  // gray: replicate; RGBA: alpha dropped, as PIL convert('RGB')
        rgb.at(x, y)[c] = image.at(x, y)[image.channels == 1 ? 0 : c];
  return rgb;
}

Image crop(const Image& image, int x0, int y0, int width, int height) {
  Image out(width, height, image.channels);
  for (int y = 0; y < height; ++y) std::copy_n(image.at(x0, y0 + y), size_t(width) * image.channels, out.at(0, y));
  return out;
}

}  // namespace

void read_config(ConfigReader& reader, TilingConfig& config) {
  reader.get("tile_size", config.tile_size, 1, 4096);
  reader.get("min_tiles", config.min_tiles, 1, 64);
  reader.get("max_tiles", config.max_tiles, config.min_tiles, 64);
  reader.get("use_thumbnail", config.use_thumbnail);
  reader.finish();
}

TileGrid choose_tile_grid(int width, int height, const TilingConfig& config) {
  require(width > 0 && height > 0, "image size {}x{} is empty", width, height);
  require(config.min_tiles >= 1 && config.min_tiles <= config.max_tiles,
          "tiling: min_tiles {} and max_tiles {} do not form a range", config.min_tiles, config.max_tiles);
  // The reference sorts the grids by tile count only; the order inside one count never changes
  // the result (§6.1), so take columns ascending.
  std::vector<TileGrid> grids;
  for (int n = config.min_tiles; n <= config.max_tiles; ++n)
    for (int cols = 1; cols <= n; ++cols)
      if (n % cols == 0) grids.push_back({cols, n / cols});

  const double aspect = static_cast<double>(width) / height;
  const double area = static_cast<double>(width) * height;
  const double tile = config.tile_size;
  TileGrid best;
  double best_diff = std::numeric_limits<double>::infinity();
  for (const TileGrid& g : grids) {
    const double diff = std::abs(aspect - static_cast<double>(g.cols) / g.rows);
    if (diff < best_diff) {
      best_diff = diff;
      best = g;
    } else if (diff == best_diff && area > 0.5 * tile * tile * g.cols * g.rows) {
      best = g;
    }
  }
  return best;
}

int tile_count(const TileGrid& grid, const TilingConfig& config) {
  const int crops = grid.cols * grid.rows;
  return crops + (config.use_thumbnail && crops > 1 ? 1 : 0);
}

Image resize_bicubic(const Image& image, int width, int height) {
  require(width > 0 && height > 0, "cannot resize to {}x{}", width, height);
  require(!image.empty(), "cannot resize an empty image");
  Image out = image;
  if (width != image.width) out = resample_pass(out, width, true);
  if (height != image.height) out = resample_pass(out, height, false);
  return out;
}

std::vector<Image> make_tiles(const Image& image, const TilingConfig& config) {
  const Image rgb = to_rgb(image);
  const TileGrid grid = choose_tile_grid(rgb.width, rgb.height, config);
  const int s = config.tile_size;
  const Image resized = resize_bicubic(rgb, s * grid.cols, s * grid.rows);
  std::vector<Image> tiles;
  for (int r = 0; r < grid.rows; ++r)
    for (int c = 0; c < grid.cols; ++c) tiles.push_back(crop(resized, c * s, r * s, s, s));
  if (config.use_thumbnail && tiles.size() > 1) tiles.push_back(resize_bicubic(rgb, s, s));
  return tiles;
}

float normalized_value(uint8_t value, int channel) {
  // ImageNet statistics (§6.2), as float32 like torchvision's Normalize tensors.
  static constexpr float kMean[3] = {0.485f, 0.456f, 0.406f};
  static constexpr float kStd[3] = {0.229f, 0.224f, 0.225f};
  return (static_cast<float>(value) / 255.0f - kMean[channel]) / kStd[channel];
}

at::Tensor pixel_values(const Image& image, const TilingConfig& config) {
  const std::vector<Image> tiles = make_tiles(image, config);
  const int s = config.tile_size;
  torch::Tensor out = torch::empty({static_cast<int64_t>(tiles.size()), 3, s, s});
  float* data = out.data_ptr<float>();
  for (const Image& tile : tiles)
    for (int c = 0; c < 3; ++c)
      for (int y = 0; y < s; ++y)
        for (int x = 0; x < s; ++x) *data++ = normalized_value(tile.at(x, y)[c], c);
  return out;
}

}  // namespace sgdrive::vlm
