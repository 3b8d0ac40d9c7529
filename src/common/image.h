// 8-bit images (RGB or gray) in row-major interleaved layout, and their PNG / JPEG codecs.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace sgdrive {

struct Image {
  int width = 0, height = 0, channels = 3;
  std::vector<uint8_t> pixels;  // height * width * channels

  Image() = default;
  Image(int w, int h, int c = 3) : width(w), height(h), channels(c), pixels(size_t(w) * h * c, 0) {}
  uint8_t* at(int x, int y) { return &pixels[(size_t(y) * width + x) * channels]; }
  const uint8_t* at(int x, int y) const { return &pixels[(size_t(y) * width + x) * channels]; }
  bool empty() const { return pixels.empty(); }
};

std::string encode_png(const Image& image);
std::string encode_jpeg(const Image& image, int quality = 90);
// Width, height and channels from a PNG or JPEG header, without decoding; a truncated JPEG (no
// end-of-image marker) is an error too. `what` names the source in the error.
struct ImageInfo {
  int width = 0, height = 0, channels = 0;
};
ImageInfo image_info(const std::string& bytes, const std::string& what);
// Decodes PNG or JPEG bytes to 8-bit gray or RGB with the pixel values Pillow's
// Image.open(...).convert('RGB') gives (gray left as one channel): JPEG through libjpeg-turbo, as
// Pillow decodes it; PNG through libpng with Pillow's conversions (alpha dropped, palettes looked
// up, low bit depths scaled, 16-bit samples cut to the high byte, 16-bit gray clipped at 255).
// `what` names the source in the error.
Image decode_image(const std::string& bytes, const std::string& what);
void write_png(const std::string& path, const Image& image);  // atomic
Image read_image(const std::string& path);

}  // namespace sgdrive
