#include "navsim/geopackage_geometry.h"

#include <cmath>
#include <cstring>

#include "common/error.h"
#include "navsim/byte_reader.h"

namespace sgdrive {
namespace {

// GeoPackage's reads on top of the shared reader: 32-bit counts, doubles.
class Reader : public ByteReader {
 public:
  Reader(const std::string& bytes, const std::string& where) : ByteReader(bytes, where, "geometry") {}

  uint32_t u32(bool little) { return uint32_t(unsigned_bytes(4, little)); }
  double f64(bool little) {
    const uint64_t bits = unsigned_bytes(8, little);
    double v;
    std::memcpy(&v, &bits, 8);
    return v;
  }

  // A count of items of at least `min_bytes` each: more than the bytes left can hold is corrupt.
  uint32_t count(bool little, size_t min_bytes, const char* what) {
    const uint32_t n = u32(little);
    if (uint64_t(n) * min_bytes > left()) error("{} {} cannot fit in the {} bytes left", n, what, left());
    return n;
  }
};

// One WKB geometry (recursively for the multi- forms).
class Wkb {
 public:
  explicit Wkb(Reader& r) : r_(r) {}

  void read(GpkgGeometry& out, int depth = 0) {
    const uint8_t order = r_.byte();
    if (order > 1) r_.error("WKB byte order {} (0 or 1 expected)", order);
    const bool little = order == 1;
    uint32_t type = r_.u32(little);
    const uint32_t variant = type / 1000;  // ISO WKB: 0 XY, 1 XYZ, 2 XYM, 3 XYZM
    if (variant > 3) r_.error("WKB type {} (EWKB flags are not GeoPackage WKB)", type);
    dims_ = 2 + (variant == 3 ? 2 : variant > 0 ? 1 : 0);
    type %= 1000;
    using T = GpkgGeometry::Type;
    auto set_type = [&](T t) { out.type = t; };
    switch (type) {
      case 1:
        set_type(T::point);
        out.points.push_back(point(little));
        return;
      case 2:
        set_type(T::line_string);
        out.lines.push_back(points(little, "points"));
        return;
      case 3:
        set_type(T::polygon);
        out.polygons.push_back(polygon(little));
        return;
      case 4: case 5: case 6: {
        if (depth > 0) r_.error("a multi-geometry inside a multi-geometry");
        set_type(type == 4 ? T::multi_point : type == 5 ? T::multi_line_string : T::multi_polygon);
        const uint32_t n = r_.count(little, 5, "parts");
        for (uint32_t i = 0; i < n; ++i) {
          GpkgGeometry part;
          Wkb(r_).read(part, depth + 1);
          const bool fits = (type == 4 && part.type == T::point) || (type == 5 && part.type == T::line_string) ||
                            (type == 6 && part.type == T::polygon);
          if (!fits) r_.error("part {} of a multi-geometry of type {} has another type", i, type);
          for (Vec2 p : part.points) out.points.push_back(p);
          for (auto& l : part.lines) out.lines.push_back(std::move(l));
          for (auto& p : part.polygons) out.polygons.push_back(std::move(p));
        }
        return;
      }
      default:
        r_.error("WKB geometry type {} is not read (points, lines, polygons and their multi- forms)", type);
    }
  }

 private:
  Vec2 point(bool little) {
    const double x = r_.f64(little), y = r_.f64(little);
    for (int d = 2; d < dims_; ++d) r_.f64(little);  // Z and M are not used
    if (!std::isfinite(x) || !std::isfinite(y)) r_.error("a non-finite coordinate ({}, {})", x, y);
    return {x, y};
  }
  std::vector<Vec2> points(bool little, const char* what) {
    const uint32_t n = r_.count(little, size_t(8 * dims_), what);
    std::vector<Vec2> out;
    out.reserve(n);
    for (uint32_t i = 0; i < n; ++i) out.push_back(point(little));
    return out;
  }
  GpkgPolygon polygon(bool little) {
    const uint32_t rings = r_.count(little, 4, "rings");
    GpkgPolygon p;
    for (uint32_t i = 0; i < rings; ++i) {
      Ring ring = points(little, "ring points");
      if (ring.size() < 4 || !(ring.front() == ring.back()))
        r_.error("ring {} has {} points or is not closed (4 or more, first = last)", i, ring.size());
      if (i == 0) p.exterior = std::move(ring);
      else p.holes.push_back(std::move(ring));
    }
    return p;
  }

  Reader& r_;
  int dims_ = 2;
};

}  // namespace

GpkgGeometry parse_gpkg_geometry(const std::string& blob, const std::string& where) {
  Reader r(blob, where);
  if (r.byte() != 'G' || r.byte() != 'P') r.error("not a GeoPackage geometry (no 'GP' magic)");
  const uint8_t version = r.byte();
  if (version != 0) r.error("GeoPackage binary version {} (0 expected)", version);
  const uint8_t flags = r.byte();
  if (flags & 0x20) r.error("extended GeoPackage geometry types are not read");
  const bool little = flags & 1;
  GpkgGeometry out;
  out.srs_id = int32_t(r.u32(little));
  const int envelope = (flags >> 1) & 7;
  static const size_t kEnvelopeBytes[] = {0, 32, 48, 48, 64};
  if (envelope > 4) r.error("envelope indicator {} (0 to 4 expected)", envelope);
  r.skip(kEnvelopeBytes[envelope]);
  if (flags & 0x10) return out;  // an empty geometry
  Wkb(r).read(out);
  if (r.left() != 0) r.error("{} bytes after the geometry", r.left());
  return out;
}

}  // namespace sgdrive
