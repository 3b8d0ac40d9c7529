// Small Cairo helpers shared by the report figures: an opaque ARGB32 canvas that converts to an
// sgdrive::Image, hex colours, image painting, toy-API text, paths in pixels and the legend.
#pragma once

#include <cairo.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/image.h"
#include "geometry/se2.h"

namespace sgdrive {

// An image surface filled with `background`, and its drawing context.
class Canvas {
 public:
  Canvas(int width, int height, uint32_t background_rgb);

  cairo_t* cr() const { return cr_.get(); }
  int width() const { return width_; }
  int height() const { return height_; }

  // RGB, 3 channels. Cairo's ARGB32 pixels are native-endian uint32 words (A in the top byte)
  // with premultiplied colour; this reads words, not bytes, and undoes the premultiplication.
  Image to_image() const;

 private:
  int width_, height_;
  std::unique_ptr<cairo_surface_t, void (*)(cairo_surface_t*)> surface_;
  std::unique_ptr<cairo_t, void (*)(cairo_t*)> cr_;
};

// 0xRRGGBB with an alpha in [0, 1].
void set_color(cairo_t* cr, uint32_t rgb, double alpha = 1);
// Linear blend of two 0xRRGGBB colours: t = 0 gives a, t = 1 gives b.
uint32_t mix_colors(uint32_t a, uint32_t b, double t);

// Paints `image` (1, 3 or 4 channels) with its top-left corner at (x, y), scaled by `scale`.
void paint_image(cairo_t* cr, const Image& image, double x, double y, double scale);

// Text with its baseline starting at (x, y), in the sans-serif face; returns its advance width.
double draw_text(cairo_t* cr, const std::string& text, double x, double y, double size, uint32_t rgb,
                 bool bold = false);
double text_width(cairo_t* cr, const std::string& text, double size, bool bold = false);

// A rounded, translucent white panel that keeps legends and headers readable over the map.
void draw_panel(cairo_t* cr, double x, double y, double width, double height);

// Paths through pixel points: traced (a new path), filled opaque, or stroked open with
// dash = {on, off} in pixels (empty for a solid line).
void trace(cairo_t* cr, const std::vector<Vec2>& px, bool closed);
void fill(cairo_t* cr, const std::vector<Vec2>& px, uint32_t rgb);
void stroke(cairo_t* cr, const std::vector<Vec2>& px, uint32_t rgb, double width, std::vector<double> dash = {});
// Filled dots with a thin white rim (trajectory poses).
void draw_dots(cairo_t* cr, const std::vector<Vec2>& px, uint32_t rgb, double radius);

// A legend entry's swatch: a filled square, a square outline, or a line with a dot.
enum class Swatch { box, outline, line };
struct LegendEntry {
  std::string label;
  uint32_t rgb;
  Swatch swatch;
};

// Entries flow left to right in rows on a panel whose bottom-left corner lies `pad` (7 ui px)
// inside (left, bottom), wrapping before x = right; ui scales text and swatches.
void draw_legend(cairo_t* cr, const std::vector<LegendEntry>& entries, double left, double bottom, double right,
                 double ui);
// The height draw_legend's panel and its outer pad take with the same arguments.
double legend_height(cairo_t* cr, const std::vector<LegendEntry>& entries, double left, double right, double ui);

}  // namespace sgdrive
