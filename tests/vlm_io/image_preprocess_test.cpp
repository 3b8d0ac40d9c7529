#include "model/vlm/image_preprocess.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "common/error.h"

namespace sgdrive::vlm {

void PrintTo(const TileGrid& grid, std::ostream* out) { *out << "(" << grid.cols << ", " << grid.rows << ")"; }

namespace {

Image row_image(const std::vector<uint8_t>& values) {  // 1 pixel high, gray
  Image image(static_cast<int>(values.size()), 1, 1);
  image.pixels = values;
  return image;
}

// Every pixel gets a distinct colour from its position.
Image position_image(int width, int height) {
  Image image(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      image.at(x, y)[0] = static_cast<uint8_t>(x * 7);
      image.at(x, y)[1] = static_cast<uint8_t>(y * 11);
      image.at(x, y)[2] = static_cast<uint8_t>(x * 3 + y * 5 + 1);
    }
  return image;
}

bool same_pixels(const Image& a, const Image& b) {
  return a.width == b.width && a.height == b.height && a.channels == b.channels && a.pixels == b.pixels;
}

// §6.3, computed with the reference selection rule (448 tiles, 1..12, thumbnail).
TEST(ImagePreprocess, WorkedExampleTableOfSection63) {
  struct Row {
    int width, height, cols, rows, tiles;
  };
  const Row table[] = {{448, 448, 1, 1, 1},  {500, 500, 1, 1, 1},   {896, 448, 2, 1, 3},    {800, 600, 4, 3, 13},
                       {640, 480, 4, 3, 13}, {1024, 768, 4, 3, 13}, {1920, 1080, 4, 2, 9},  {1280, 720, 4, 2, 9},
                       {1000, 200, 5, 1, 6}, {300, 1200, 1, 4, 5},  {2000, 100, 12, 1, 13}, {100, 2000, 1, 12, 13}};
  const TilingConfig config;
  for (const Row& row : table) {
    TileGrid grid = choose_tile_grid(row.width, row.height, config);
    EXPECT_EQ(grid.cols, row.cols) << row.width << "x" << row.height;
    EXPECT_EQ(grid.rows, row.rows) << row.width << "x" << row.height;
    EXPECT_EQ(tile_count(grid, config), row.tiles) << row.width << "x" << row.height;
  }
}

TEST(ImagePreprocess, TiesPreferMoreTilesOnlyForLargeImages) {
  // Aspect 2: (2,1) and (4,2) are both exact. (4,2) wins when the area exceeds half of its
  // 8 tiles: 0.5·16²·8 = 1024 pixels for 16-pixel tiles.
  TilingConfig tiny;
  tiny.tile_size = 16;
  EXPECT_EQ(choose_tile_grid(32, 16, tiny), (TileGrid{2, 1}));  // 512 px
  EXPECT_EQ(choose_tile_grid(64, 32, tiny), (TileGrid{4, 2}));  // 2048 px
  TilingConfig few;
  few.max_tiles = 6;
  EXPECT_EQ(choose_tile_grid(2000, 100, few), (TileGrid{6, 1}));
  few.min_tiles = 2;
  // (1,1) excluded: (2,2) is the first exact square grid of 2..6 tiles.
  EXPECT_EQ(choose_tile_grid(448, 448, few), (TileGrid{2, 2}));
  TilingConfig no_thumbnail;
  no_thumbnail.use_thumbnail = false;
  EXPECT_EQ(tile_count({4, 3}, no_thumbnail), 12);
  EXPECT_THROW(choose_tile_grid(0, 10, TilingConfig{}), Error);
}

TEST(ImagePreprocess, ResizeToTheSameSizeIsIdentity) {
  Image image = position_image(9, 5);
  EXPECT_TRUE(same_pixels(resize_bicubic(image, 9, 5), image));
}

TEST(ImagePreprocess, ResamplerMatchesHandComputedPilValues) {
  // 2 → 1: scale 2, support 4; both pixels weigh bicubic(0.25) → 1/2 each = 2^21 in fixed
  // point; out = floor((2^21 + 2^21·(a + b)) / 2^22) = round-half-up((a + b) / 2).
  EXPECT_EQ(resize_bicubic(row_image({10, 21}), 1, 1).pixels, (std::vector<uint8_t>{16}));
  EXPECT_EQ(resize_bicubic(row_image({10, 20}), 1, 1).pixels, (std::vector<uint8_t>{15}));
  // 4 → 1: weights bicubic(±0.375) = 0.727539, bicubic(±0.125) = 0.963867, normalised and in
  // fixed point 902066, 1195086, 1195086, 902066; out = (2^21 + Σ v·k) >> 22.
  EXPECT_EQ(resize_bicubic(row_image({0, 0, 0, 255}), 1, 1).pixels, (std::vector<uint8_t>{55}));
  EXPECT_EQ(resize_bicubic(row_image({0, 100, 200, 50}), 1, 1).pixels, (std::vector<uint8_t>{96}));
  // 2 → 4 (upscale, support 2): weights per output pixel (fixed point)
  // [4564390, -370086], [3325484, 868820], [868820, 3325484], [-370086, 4564390]; the overshoot
  // of the first and last pixel is clipped to 0 and 255.
  EXPECT_EQ(resize_bicubic(row_image({0, 255}), 4, 1).pixels, (std::vector<uint8_t>{0, 53, 202, 255}));
  // The vertical pass uses the same weights: a column behaves like the row.
  Image column(1, 2, 1);
  column.pixels = {0, 255};
  EXPECT_EQ(resize_bicubic(column, 1, 4).pixels, (std::vector<uint8_t>{0, 53, 202, 255}));
}

TEST(ImagePreprocess, EachPassRoundsToUint8) {
  // 2×2 → 1×1: rows give 16 (10, 21) and 15 (10, 20), then the column (16, 15) gives 16.
  // Without rounding between the passes the mean 15.25 would give 15.
  Image image(2, 2, 1);
  image.pixels = {10, 21, 10, 20};
  EXPECT_EQ(resize_bicubic(image, 1, 1).pixels, (std::vector<uint8_t>{16}));
}

TEST(ImagePreprocess, ConstantImagesStayConstant) {
  for (auto [w, h] : {std::pair{3, 9}, {13, 2}, {1, 1}, {40, 17}}) {
    Image image(7, 5);
    std::fill(image.pixels.begin(), image.pixels.end(), 173);
    Image out = resize_bicubic(image, w, h);
    ASSERT_EQ(out.pixels.size(), size_t(w) * h * 3);
    for (uint8_t v : out.pixels) ASSERT_EQ(v, 173) << w << "x" << h;
  }
}

TEST(ImagePreprocess, TilesAreRowMajorCropsThenTheThumbnail) {
  // 12×8 with 4-pixel tiles: aspect 1.5 → (3, 2) exactly, so the resize is the identity and each
  // tile is a plain crop of the input.
  TilingConfig config;
  config.tile_size = 4;
  Image image = position_image(12, 8);
  std::vector<Image> tiles = make_tiles(image, config);
  ASSERT_EQ(tiles.size(), 7u);
  for (int t = 0; t < 6; ++t) {
    const int x0 = 4 * (t % 3), y0 = 4 * (t / 3);
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 4; ++x)
        for (int c = 0; c < 3; ++c) ASSERT_EQ(tiles[t].at(x, y)[c], image.at(x0 + x, y0 + y)[c]) << t;
  }
  EXPECT_TRUE(same_pixels(tiles[6], resize_bicubic(image, 4, 4)));

  config.use_thumbnail = false;
  EXPECT_EQ(make_tiles(image, config).size(), 6u);
}

TEST(ImagePreprocess, TilesAreCropsOfTheResizedImage) {
  TilingConfig config;
  config.tile_size = 4;
  Image image = position_image(10, 5);  // aspect 2 → (2, 1), resized to 8×4
  std::vector<Image> tiles = make_tiles(image, config);
  ASSERT_EQ(tiles.size(), 3u);
  Image resized = resize_bicubic(image, 8, 4);
  for (int t = 0; t < 2; ++t)
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 4; ++x)
        for (int c = 0; c < 3; ++c) ASSERT_EQ(tiles[t].at(x, y)[c], resized.at(4 * t + x, y)[c]);
  EXPECT_TRUE(same_pixels(tiles[2], resize_bicubic(image, 4, 4)));

  // One tile: no thumbnail.
  EXPECT_EQ(make_tiles(position_image(4, 4), config).size(), 1u);
}

TEST(ImagePreprocess, NormalisationIsImageNetInFloat32) {
  // (v / 255 − mean) / std per channel.
  EXPECT_NEAR(normalized_value(0, 0), -0.485 / 0.229, 1e-6);
  EXPECT_NEAR(normalized_value(255, 1), (1 - 0.456) / 0.224, 1e-6);
  EXPECT_NEAR(normalized_value(128, 2), (128 / 255.0 - 0.406) / 0.225, 1e-6);
  EXPECT_NEAR(normalized_value(0, 2), -1.8044444, 1e-6);
}

TEST(ImagePreprocess, PixelValuesAreNchwNormalisedTiles) {
  TilingConfig config;
  config.tile_size = 4;
  Image image = position_image(12, 8);
  torch::Tensor pv = pixel_values(image, config);
  EXPECT_EQ(pv.sizes().vec(), (std::vector<int64_t>{7, 3, 4, 4}));
  EXPECT_EQ(pv.scalar_type(), torch::kFloat32);
  // Tile 4 = row 1, column 1: its pixel (x=2, y=3) is input pixel (6, 7).
  for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(pv[4][c][3][2].item<float>(), normalized_value(image.at(6, 7)[c], c));

  Image gray(4, 4, 1);
  std::fill(gray.pixels.begin(), gray.pixels.end(), 200);
  torch::Tensor g = pixel_values(gray, config);
  EXPECT_EQ(g.sizes().vec(), (std::vector<int64_t>{1, 3, 4, 4}));
  for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(g[0][c][0][0].item<float>(), normalized_value(200, c));
}

}  // namespace
}  // namespace sgdrive::vlm
