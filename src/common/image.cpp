#include "common/image.h"

#include <stb/stb_image.h>
#include <stb/stb_image_write.h>

#include "common/atomic_file.h"
#include "common/error.h"

namespace sgdrive {
namespace {

void append_bytes(void* context, void* data, int size) {
  static_cast<std::string*>(context)->append(static_cast<const char*>(data), size);
}

}  // namespace

std::string encode_png(const Image& image) {
  std::string out;
  stbi_write_png_to_func(append_bytes, &out, image.width, image.height, image.channels,
                         image.pixels.data(), image.width * image.channels);
  if (out.empty()) fail("PNG encoding failed ({}x{})", image.width, image.height);
  return out;
}

std::string encode_jpeg(const Image& image, int quality) {
  std::string out;
  stbi_write_jpg_to_func(append_bytes, &out, image.width, image.height, image.channels,
                         image.pixels.data(), quality);
  if (out.empty()) fail("JPEG encoding failed ({}x{})", image.width, image.height);
  return out;
}

ImageInfo image_info(const std::string& bytes, const std::string& what) {
  ImageInfo info;
  if (!stbi_info_from_memory(reinterpret_cast<const unsigned char*>(bytes.data()), static_cast<int>(bytes.size()),
                             &info.width, &info.height, &info.channels))
    fail("{}: not a PNG or JPEG image ({})", what, stbi_failure_reason());
  const bool jpeg = bytes.size() >= 2 && uint8_t(bytes[0]) == 0xFF && uint8_t(bytes[1]) == 0xD8;
  if (jpeg && bytes.find("\xFF\xD9", bytes.size() >= 64 ? bytes.size() - 64 : 0) == std::string::npos)
    fail("{}: truncated JPEG (no end-of-image marker)", what);
  return info;
}

Image decode_image(const std::string& bytes, const std::string& what) {
  int w = 0, h = 0, c = 0;
  unsigned char* data = stbi_load_from_memory(reinterpret_cast<const unsigned char*>(bytes.data()),
                                              static_cast<int>(bytes.size()), &w, &h, &c, 0);
  if (!data) fail("{}: cannot decode image ({})", what, stbi_failure_reason());
  Image image(w, h, c);
  std::copy(data, data + image.pixels.size(), image.pixels.begin());
  stbi_image_free(data);
  return image;
}

void write_png(const std::string& path, const Image& image) { write_file_atomic(path, encode_png(image)); }

Image read_image(const std::string& path) { return decode_image(read_file(path), path); }

}  // namespace sgdrive
