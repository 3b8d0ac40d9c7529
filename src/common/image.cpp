#include "common/image.h"

#include <jpeglib.h>
#include <png.h>
#include <stb/stb_image.h>
#include <stb/stb_image_write.h>

#include <algorithm>
#include <csetjmp>
#include <cstring>
#include <vector>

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

namespace {

// Larger images are refused before anything is allocated for them (a 1920x1080 camera is 2^21).
constexpr uint64_t kMaxPixels = uint64_t(1) << 28;

// JPEG through libjpeg-turbo, as Pillow decodes it (its defaults: the accurate integer DCT, fancy
// upsampling; YCbCr and RGB files to RGB, gray stays gray). libjpeg reports errors through a
// longjmp, so the decoding function keeps only plain locals across the setjmp.
struct JpegError {
  jpeg_error_mgr manager;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void jpeg_error_exit(j_common_ptr info) {
  JpegError* error = reinterpret_cast<JpegError*>(info->err);
  (*info->err->format_message)(info, error->message);
  std::longjmp(error->jump, 1);
}

void jpeg_silent(j_common_ptr, int) {}  // corrupt-data warnings: libjpeg goes on, as Pillow does

// Decodes into `image`; returns the error message, empty on success.
std::string decode_jpeg(const std::string& bytes, Image& image) {
  jpeg_decompress_struct info;
  JpegError error;
  info.err = jpeg_std_error(&error.manager);
  error.manager.error_exit = jpeg_error_exit;
  error.manager.emit_message = jpeg_silent;
  if (setjmp(error.jump)) {
    jpeg_destroy_decompress(&info);
    return error.message;
  }
  jpeg_create_decompress(&info);
  jpeg_mem_src(&info, reinterpret_cast<const unsigned char*>(bytes.data()), static_cast<unsigned long>(bytes.size()));
  jpeg_read_header(&info, TRUE);
  if (info.jpeg_color_space == JCS_CMYK || info.jpeg_color_space == JCS_YCCK) {
    jpeg_destroy_decompress(&info);
    return "CMYK JPEGs are not supported";
  }
  if (uint64_t(info.image_width) * info.image_height > kMaxPixels) {
    jpeg_destroy_decompress(&info);
    return "an image larger than 2^28 pixels";
  }
  info.out_color_space = info.jpeg_color_space == JCS_GRAYSCALE ? JCS_GRAYSCALE : JCS_RGB;
  jpeg_start_decompress(&info);
  image.width = int(info.output_width), image.height = int(info.output_height);
  image.channels = info.output_components;
  image.pixels.assign(size_t(image.width) * image.height * image.channels, 0);
  while (info.output_scanline < info.output_height) {
    JSAMPROW row = image.pixels.data() + size_t(info.output_scanline) * image.width * image.channels;
    jpeg_read_scanlines(&info, &row, 1);
  }
  jpeg_finish_decompress(&info);
  jpeg_destroy_decompress(&info);
  return "";
}

// PNG through libpng, converted as Pillow's open(...).convert('RGB') converts (gray kept gray):
// alpha and tRNS dropped, palettes looked up, 1/2/4-bit gray scaled to 8 bits, 16-bit samples
// cut to their high byte, except 16-bit gray without alpha, which Pillow opens as 32-bit
// integers and clips to 255.
struct PngInput {
  const std::string& bytes;
  size_t pos = 8;
};

void png_read_memory(png_structp png, png_bytep out, png_size_t size) {
  auto* in = static_cast<PngInput*>(png_get_io_ptr(png));
  if (size > in->bytes.size() - in->pos) png_error(png, "truncated PNG data");
  std::memcpy(out, in->bytes.data() + in->pos, size);
  in->pos += size;
}

void png_error_exit(png_structp png, png_const_charp message) {
  auto* buffer = static_cast<std::string*>(png_get_error_ptr(png));
  *buffer = message;
  png_longjmp(png, 1);
}

void png_silent(png_structp, png_const_charp) {}

// libpng's errors longjmp back to the setjmp of the phase they happen in; no C++ object is made or
// resized inside a phase (the buffers are allocated between the two).
bool png_read_header(png_structp png, png_infop info, PngInput& input, bool& clip16) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_read_fn(png, &input, png_read_memory);
  png_set_sig_bytes(png, 8);
  png_read_info(png, info);
  const int type = png_get_color_type(png, info), depth = png_get_bit_depth(png, info);
  clip16 = type == PNG_COLOR_TYPE_GRAY && depth == 16;
  if (type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (type == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  // Expanding a palette also turns its tRNS into an alpha channel: stripped as well.
  if ((type & PNG_COLOR_MASK_ALPHA) || png_get_valid(png, info, PNG_INFO_tRNS)) png_set_strip_alpha(png);
  if (depth == 16 && !clip16) png_set_strip_16(png);  // the high byte
  if (clip16) png_set_swap(png);                      // native-endian 16-bit samples
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  return true;
}

bool png_read_rows(png_structp png, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_image(png, rows);
  return true;
}

std::string decode_png(const std::string& bytes, Image& image) {
  std::string message;
  PngInput input{bytes};
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &message, png_error_exit, png_silent);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  bool clip16 = false;
  if (!info || !png_read_header(png, info, input, clip16)) {
    png_destroy_read_struct(&png, info ? &info : nullptr, nullptr);
    return info ? message : "out of memory";
  }
  image.width = int(png_get_image_width(png, info)), image.height = int(png_get_image_height(png, info));
  image.channels = png_get_channels(png, info);
  if (uint64_t(image.width) * uint64_t(image.height) > kMaxPixels) {
    png_destroy_read_struct(&png, &info, nullptr);
    return "an image larger than 2^28 pixels";
  }
  const size_t row_bytes = png_get_rowbytes(png, info);
  std::vector<uint8_t> data(row_bytes * size_t(image.height));
  std::vector<png_bytep> rows(size_t(image.height));
  for (int y = 0; y < image.height; ++y) rows[size_t(y)] = data.data() + row_bytes * size_t(y);
  const bool read = png_read_rows(png, rows.data());
  png_destroy_read_struct(&png, &info, nullptr);
  if (!read) return message;
  image.pixels.resize(size_t(image.width) * image.height * image.channels);
  if (clip16) {
    for (size_t i = 0; i < image.pixels.size(); ++i) {
      uint16_t v;
      std::memcpy(&v, data.data() + 2 * i, 2);
      image.pixels[i] = uint8_t(std::min<int>(v, 255));
    }
  } else {
    std::copy(data.begin(), data.end(), image.pixels.begin());
  }
  return "";
}

}  // namespace

Image decode_image(const std::string& bytes, const std::string& what) {
  Image image;
  std::string error;
  if (bytes.size() >= 3 && uint8_t(bytes[0]) == 0xFF && uint8_t(bytes[1]) == 0xD8 && uint8_t(bytes[2]) == 0xFF)
    error = decode_jpeg(bytes, image);
  else if (bytes.size() >= 8 && png_sig_cmp(reinterpret_cast<png_const_bytep>(bytes.data()), 0, 8) == 0)
    error = decode_png(bytes, image);
  else
    error = "not a PNG or JPEG image";
  if (!error.empty()) fail("{}: cannot decode image ({})", what, error);
  return image;
}

void write_png(const std::string& path, const Image& image) { write_file_atomic(path, encode_png(image)); }

Image read_image(const std::string& path) { return decode_image(read_file(path), path); }

}  // namespace sgdrive
