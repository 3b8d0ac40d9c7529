#include "report/draw.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "common/error.h"

namespace sgdrive {

Canvas::Canvas(int width, int height, uint32_t background_rgb)
    : width_(width),
      height_(height),
      surface_(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width, height), cairo_surface_destroy),
      cr_(cairo_create(surface_.get()), cairo_destroy) {
  require(cairo_surface_status(surface_.get()) == CAIRO_STATUS_SUCCESS, "cannot create a {}x{} drawing surface",
          width, height);
  set_color(cr(), background_rgb);
  cairo_paint(cr());
}

Image Canvas::to_image() const {
  cairo_surface_flush(surface_.get());
  const unsigned char* data = cairo_image_surface_get_data(surface_.get());
  int stride = cairo_image_surface_get_stride(surface_.get());
  Image image(width_, height_, 3);
  for (int y = 0; y < height_; ++y) {
    for (int x = 0; x < width_; ++x) {
      uint32_t word;
      std::memcpy(&word, data + size_t(y) * stride + size_t(x) * 4, 4);
      uint32_t a = word >> 24;
      uint8_t* out = image.at(x, y);
      for (int c = 0; c < 3; ++c) {
        uint32_t v = (word >> (16 - 8 * c)) & 0xff;
        out[c] = static_cast<uint8_t>(a == 255 || a == 0 ? v : (v * 255 + a / 2) / a);
      }
    }
  }
  return image;
}

void set_color(cairo_t* cr, uint32_t rgb, double alpha) {
  cairo_set_source_rgba(cr, ((rgb >> 16) & 0xff) / 255.0, ((rgb >> 8) & 0xff) / 255.0, (rgb & 0xff) / 255.0, alpha);
}

uint32_t mix_colors(uint32_t a, uint32_t b, double t) {
  uint32_t out = 0;
  for (int shift = 0; shift <= 16; shift += 8) {
    double va = (a >> shift) & 0xff, vb = (b >> shift) & 0xff;
    out |= static_cast<uint32_t>(std::lround(va + (vb - va) * t)) << shift;
  }
  return out;
}

void paint_image(cairo_t* cr, const Image& image, double x, double y, double scale) {
  require(image.channels == 1 || image.channels == 3 || image.channels == 4,
          "cannot draw an image with {} channels", image.channels);
  require(image.pixels.size() == size_t(image.width) * image.height * image.channels,
          "image buffer holds {} bytes, {}x{}x{} expected", image.pixels.size(), image.width, image.height,
          image.channels);
  std::unique_ptr<cairo_surface_t, void (*)(cairo_surface_t*)> surface(
      cairo_image_surface_create(CAIRO_FORMAT_ARGB32, image.width, image.height), cairo_surface_destroy);
  unsigned char* data = cairo_image_surface_get_data(surface.get());
  int stride = cairo_image_surface_get_stride(surface.get());
  for (int py = 0; py < image.height; ++py) {
    for (int px = 0; px < image.width; ++px) {
      const uint8_t* p = image.at(px, py);
      uint32_t r = p[0], g = p[image.channels >= 3 ? 1 : 0], b = p[image.channels >= 3 ? 2 : 0];
      uint32_t a = image.channels == 4 ? p[3] : 255;
      auto premultiply = [a](uint32_t v) { return (v * a + 127) / 255; };
      uint32_t word = a << 24 | premultiply(r) << 16 | premultiply(g) << 8 | premultiply(b);
      std::memcpy(data + size_t(py) * stride + size_t(px) * 4, &word, 4);
    }
  }
  cairo_surface_mark_dirty(surface.get());
  cairo_save(cr);
  cairo_translate(cr, x, y);
  cairo_scale(cr, scale, scale);
  cairo_set_source_surface(cr, surface.get(), 0, 0);
  cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_GOOD);
  // PAD: edge pixels are not blended with transparent black at the image border.
  cairo_pattern_set_extend(cairo_get_source(cr), CAIRO_EXTEND_PAD);
  cairo_rectangle(cr, 0, 0, image.width, image.height);
  cairo_fill(cr);
  cairo_restore(cr);
}

namespace {

void select_font(cairo_t* cr, double size, bool bold) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
}

}  // namespace

double text_width(cairo_t* cr, const std::string& text, double size, bool bold) {
  select_font(cr, size, bold);
  cairo_text_extents_t extents;
  cairo_text_extents(cr, text.c_str(), &extents);
  return extents.x_advance;
}

double draw_text(cairo_t* cr, const std::string& text, double x, double y, double size, uint32_t rgb, bool bold) {
  double width = text_width(cr, text, size, bold);
  set_color(cr, rgb);
  cairo_move_to(cr, x, y);
  cairo_show_text(cr, text.c_str());
  cairo_new_path(cr);
  return width;
}

void draw_panel(cairo_t* cr, double x, double y, double width, double height) {
  double r = std::min(6.0, std::min(width, height) / 4);
  cairo_new_sub_path(cr);
  cairo_arc(cr, x + width - r, y + r, r, -M_PI / 2, 0);
  cairo_arc(cr, x + width - r, y + height - r, r, 0, M_PI / 2);
  cairo_arc(cr, x + r, y + height - r, r, M_PI / 2, M_PI);
  cairo_arc(cr, x + r, y + r, r, M_PI, 3 * M_PI / 2);
  cairo_close_path(cr);
  set_color(cr, 0xffffff, 0.85);
  cairo_fill_preserve(cr);
  set_color(cr, 0xbdbdbd);
  cairo_set_line_width(cr, 1);
  cairo_stroke(cr);
}

void trace(cairo_t* cr, const std::vector<Vec2>& px, bool closed) {
  cairo_new_path(cr);
  for (size_t i = 0; i < px.size(); ++i) {
    if (i == 0) cairo_move_to(cr, px[i].x, px[i].y);
    else cairo_line_to(cr, px[i].x, px[i].y);
  }
  if (closed) cairo_close_path(cr);
}

void fill(cairo_t* cr, const std::vector<Vec2>& px, uint32_t rgb) {
  trace(cr, px, true);
  set_color(cr, rgb);
  cairo_fill(cr);
}

void stroke(cairo_t* cr, const std::vector<Vec2>& px, uint32_t rgb, double width, std::vector<double> dash) {
  trace(cr, px, false);
  set_color(cr, rgb);
  cairo_set_line_width(cr, width);
  cairo_set_dash(cr, dash.data(), static_cast<int>(dash.size()), 0);
  cairo_stroke(cr);
  cairo_set_dash(cr, nullptr, 0, 0);
}

void draw_dots(cairo_t* cr, const std::vector<Vec2>& px, uint32_t rgb, double radius) {
  for (Vec2 p : px) {
    cairo_new_path(cr);
    cairo_arc(cr, p.x, p.y, radius, 0, 2 * M_PI);
    set_color(cr, rgb);
    cairo_fill_preserve(cr);
    set_color(cr, 0xffffff);
    cairo_set_line_width(cr, 0.8);
    cairo_stroke(cr);
  }
}

namespace {

void draw_swatch(cairo_t* cr, const LegendEntry& e, double x, double cy, double swatch, double ui) {
  double s = swatch * 0.7, x0 = x + (swatch - s) / 2;
  std::vector<Vec2> square{{x0, cy - s / 2}, {x0 + s, cy - s / 2}, {x0 + s, cy + s / 2}, {x0, cy + s / 2}};
  switch (e.swatch) {
    case Swatch::box: fill(cr, square, e.rgb); break;
    case Swatch::outline:
      square.push_back(square.front());
      stroke(cr, square, e.rgb, 1.6 * ui);
      break;
    case Swatch::line:
      stroke(cr, {{x, cy}, {x + swatch, cy}}, e.rgb, 2.2 * ui);
      draw_dots(cr, {{x + swatch / 2, cy}}, e.rgb, 2.4 * ui);
      break;
  }
}

// Sizes of the legend in pixels at ui scale 1.
struct LegendMetrics {
  double font, row, pad, swatch, gap, spacing;
  explicit LegendMetrics(double ui)
      : font(11 * ui), row(17 * ui), pad(7 * ui), swatch(14 * ui), gap(5 * ui), spacing(14 * ui) {}
};

struct LegendLayout {
  std::vector<Vec2> cells;  // (x offset, row) of each entry
  double width = 0;
  int rows = 1;
};

LegendLayout layout_legend(cairo_t* cr, const std::vector<LegendEntry>& entries, double left, double right,
                           const LegendMetrics& m) {
  LegendLayout layout;
  double x = 0, limit = right - left - 3 * m.pad;
  for (const LegendEntry& e : entries) {
    double w = m.swatch + m.gap + text_width(cr, e.label, m.font);
    if (x > 0 && x + w > limit) x = 0, ++layout.rows;
    layout.cells.push_back({x, double(layout.rows - 1)});
    layout.width = std::max(layout.width, x + w);
    x += w + m.spacing;
  }
  return layout;
}

}  // namespace

double legend_height(cairo_t* cr, const std::vector<LegendEntry>& entries, double left, double right, double ui) {
  LegendMetrics m(ui);
  return layout_legend(cr, entries, left, right, m).rows * m.row + 3 * m.pad;
}

void draw_legend(cairo_t* cr, const std::vector<LegendEntry>& entries, double left, double bottom, double right,
                 double ui) {
  constexpr uint32_t kText = 0x262626;
  LegendMetrics m(ui);
  LegendLayout layout = layout_legend(cr, entries, left, right, m);
  double h = layout.rows * m.row + 2 * m.pad, panel_left = left + m.pad, top = bottom - m.pad - h;
  draw_panel(cr, panel_left, top, layout.width + 2 * m.pad, h);
  for (size_t i = 0; i < entries.size(); ++i) {
    double sx = panel_left + m.pad + layout.cells[i].x, cy = top + m.pad + m.row * (layout.cells[i].y + 0.5);
    draw_swatch(cr, entries[i], sx, cy, m.swatch, ui);
    draw_text(cr, entries[i].label, sx + m.swatch + m.gap, cy + m.font * 0.36, m.font, kText);
  }
}

}  // namespace sgdrive
