// Image decoding against Pillow: the committed fixtures (tests/common/fixtures, written by
// make_images.py) decoded here and by Debian's Pillow (pillow_pixels.py, run at test time) give
// the same bytes, JPEG chroma layouts and PNG colour types and depths alike.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/image.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;

const fs::path kFixtures = fs::path(SGDRIVE_SOURCE_DIR) / "tests" / "common" / "fixtures";

// Pillow's Image.open(f).convert('RGB') of every fixture, as NAME.rgb files.
const fs::path& pillow_pixels() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("sgdrive-pillow-" + std::to_string(::getpid()));
    fs::create_directories(d);
    const std::string command =
        "/usr/bin/python3 " + (kFixtures / "pillow_pixels.py").string() + " " + kFixtures.string() + " " + d.string();
    EXPECT_EQ(std::system(command.c_str()), 0) << "pillow_pixels.py failed (python3-pil needed)";
    static const std::string remove = d.string();
    std::atexit([] { fs::remove_all(remove); });
    return d;
  }();
  return dir;
}

Image rgb(const Image& image) {
  if (image.channels == 3) return image;
  Image out(image.width, image.height, 3);
  for (size_t i = 0; i < image.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c) out.pixels[3 * i + size_t(c)] = image.pixels[i];
  return out;
}

class PillowParity : public ::testing::TestWithParam<const char*> {};

TEST_P(PillowParity, SamePixels) {
  const std::string name = GetParam();
  const Image ours = rgb(read_image((kFixtures / name).string()));
  std::istringstream reference(read_file((pillow_pixels() / (name + ".rgb")).string()));
  int width = 0, height = 0;
  reference >> width >> height;
  reference.get();
  const std::string pixels((std::istreambuf_iterator<char>(reference)), std::istreambuf_iterator<char>());
  ASSERT_EQ(ours.width, width);
  ASSERT_EQ(ours.height, height);
  ASSERT_EQ(pixels.size(), ours.pixels.size());
  int different = 0;
  for (size_t i = 0; i < pixels.size(); ++i) different += uint8_t(pixels[i]) != ours.pixels[i];
  EXPECT_EQ(different, 0) << name << ": " << different << " of " << pixels.size() << " values differ";
}

INSTANTIATE_TEST_SUITE_P(Fixtures, PillowParity,
                         ::testing::Values("rgb_420.jpg", "rgb_422.jpg", "rgb_444.jpg", "rgb_420_progressive_q40.jpg",
                                           "gray.jpg", "rgb.png", "rgba.png", "gray.png", "gray_alpha.png",
                                           "palette.png", "bits1.png", "gray16.png", "gray4.png", "rgb16.png"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });

TEST(ImageDecode, GrayStaysOneChannelAndColourThree) {
  EXPECT_EQ(read_image((kFixtures / "gray.jpg").string()).channels, 1);
  EXPECT_EQ(read_image((kFixtures / "gray_alpha.png").string()).channels, 1);
  EXPECT_EQ(read_image((kFixtures / "rgba.png").string()).channels, 3);
  EXPECT_EQ(read_image((kFixtures / "palette.png").string()).channels, 3);
}

TEST(ImageDecode, DamagedFilesAreOneErrorNamingThem) {
  for (const char* name : {"rgb_420.jpg", "rgb.png"}) {
    const std::string good = read_file((kFixtures / name).string());
    for (size_t n : {size_t(0), size_t(2), size_t(20), good.size() / 2}) {
      try {
        decode_image(good.substr(0, n), name);
        if (n < good.size() / 2) ADD_FAILURE() << name << " cut to " << n << " bytes decoded";
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
      }
    }
  }
  // A PNG header that claims 2^30 x 2^30 pixels: refused before allocating.
  std::string huge = read_file((kFixtures / "gray4.png").string());
  const char side[4] = {0x40, 0, 0, 0};
  huge.replace(16, 4, side, 4);
  huge.replace(20, 4, side, 4);
  EXPECT_THROW(decode_image(huge, "huge.png"), Error);
}

}  // namespace
}  // namespace sgdrive
