// InternVL image preprocessing (docs/reference/internvl3.md §6): choose a tile grid from the aspect ratio,
// resize with PIL's bicubic "convolution" resampler, cut row-major tiles, append a thumbnail, then
// ToTensor + ImageNet normalisation into pixel_values [N, 3, S, S].
//
// Everything but pixel_values() is torch-free, so the prompt builder (which needs the tile count
// for the <IMG_CONTEXT> run, §7) and the CLI can use it.
#pragma once

#include <vector>

#include "common/config.h"
#include "common/image.h"

namespace at {
class Tensor;
}

namespace sgdrive::vlm {

struct TilingConfig {
  int tile_size = 448;        // §6.2: InternViT input size (smaller in the tiny preset)
  int min_tiles = 1;          // min_dynamic_patch
  int max_tiles = 12;         // max_dynamic_patch
  bool use_thumbnail = true;  // append the whole image as one more tile when the grid has > 1
};
void read_config(ConfigReader& reader, TilingConfig& config);

struct TileGrid {
  int cols = 1, rows = 1;
  bool operator==(const TileGrid& o) const { return cols == o.cols && rows == o.rows; }
};

// §6.1: the grid whose aspect ratio is closest to width/height; ties go to the later (more tiles)
// grid when the image covers more than half of that grid's pixels.
TileGrid choose_tile_grid(int width, int height, const TilingConfig& config);

// Tiles the image produces, thumbnail included (§6.3 "tiles incl. thumbnail").
int tile_count(const TileGrid& grid, const TilingConfig& config);

// PIL's Image.resize(size, BICUBIC) bit for bit: separable Keys cubic (a = -0.5), support widened by
// the scale when downscaling, horizontal pass then vertical pass, 22-bit fixed-point coefficients,
// uint8 rounding and clipping after each pass; a dimension whose size is unchanged is not
// resampled. Works for any channel count.
Image resize_bicubic(const Image& image, int width, int height);

// §6.2: resize to (S·cols, S·rows), crops in row-major order, then the thumbnail (the whole image
// resized to S×S) last when there is more than one crop. Gray images become RGB.
std::vector<Image> make_tiles(const Image& image, const TilingConfig& config);

// ToTensor (v / 255) then Normalize(mean = (0.485, 0.456, 0.406), std = (0.229, 0.224, 0.225)),
// in float32 as torchvision computes it; `channel` 0, 1, 2 = R, G, B.
float normalized_value(uint8_t value, int channel);

// make_tiles + normalisation: float32 [N, 3, S, S], channels RGB.
at::Tensor pixel_values(const Image& image, const TilingConfig& config);

}  // namespace sgdrive::vlm
