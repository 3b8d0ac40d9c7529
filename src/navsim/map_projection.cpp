#include "navsim/map_projection.h"

#include <array>
#include <cctype>
#include <cmath>
#include <regex>

#include "common/error.h"

namespace sgdrive {

std::optional<Crs> crs_from_epsg(int code) {
  if (code == 4326) return Crs{Crs::Kind::wgs84_geographic, 0, false};
  if (code > 32600 && code <= 32660) return Crs{Crs::Kind::wgs84_utm, code - 32600, false};
  if (code > 32700 && code <= 32760) return Crs{Crs::Kind::wgs84_utm, code - 32700, true};
  return std::nullopt;
}

std::optional<Crs> parse_crs(const std::string& text) {
  std::smatch m;
  // "EPSG:32611", "epsg:4326"; WKT's AUTHORITY["EPSG","32611"] / ID["EPSG",32611] of the whole CRS
  // is its last EPSG id (the datum and units carry their own ids earlier in the text).
  static const std::regex epsg_code(R"(^\s*[Ee][Pp][Ss][Gg]:(\d+)\s*$)");
  if (std::regex_match(text, m, epsg_code)) return crs_from_epsg(std::stoi(m[1]));
  static const std::regex proj_utm(R"(\+proj=utm\b)");
  if (std::regex_search(text, proj_utm)) {
    static const std::regex zone(R"(\+zone=(\d+))"), datum(R"(\+(datum|ellps)=WGS84\b)");
    if (!std::regex_search(text, m, zone) || !std::regex_search(text, datum)) return std::nullopt;
    int z = std::stoi(m[1]);
    if (z < 1 || z > 60) return std::nullopt;
    return Crs{Crs::Kind::wgs84_utm, z, text.find("+south") != std::string::npos};
  }
  static const std::regex proj_lonlat(R"(\+proj=(longlat|latlong|lonlat)\b)");
  if (std::regex_search(text, proj_lonlat))
    return std::regex_search(text, std::regex(R"(\+(datum|ellps)=WGS84\b)")) ? crs_from_epsg(4326) : std::nullopt;
  static const std::regex wkt_id(R"re((AUTHORITY|ID)\[\s*"EPSG"\s*,\s*"?(\d+)"?\s*\])re");
  std::optional<int> last;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), wkt_id); it != std::sregex_iterator(); ++it)
    last = std::stoi((*it)[2]);
  if (last) return crs_from_epsg(*last);
  return std::nullopt;
}

Vec2 wgs84_to_utm(Vec2 lon_lat_deg, int zone, bool south) {
  constexpr double a = 6378137.0, f = 1 / 298.257223563, k0 = 0.9996;
  constexpr double kDeg = M_PI / 180;
  const double n = f / (2 - f), e = std::sqrt(f * (2 - f));
  const double n2 = n * n, n3 = n2 * n, n4 = n3 * n, n5 = n4 * n, n6 = n5 * n;
  const double A = a / (1 + n) * (1 + n2 / 4 + n4 / 64 + n6 / 256);
  const std::array<double, 6> alpha = {
      n / 2 - 2 * n2 / 3 + 5 * n3 / 16 + 41 * n4 / 180 - 127 * n5 / 288 + 7891 * n6 / 37800,
      13 * n2 / 48 - 3 * n3 / 5 + 557 * n4 / 1440 + 281 * n5 / 630 - 1983433 * n6 / 1935360,
      61 * n3 / 240 - 103 * n4 / 140 + 15061 * n5 / 26880 + 167603 * n6 / 181440,
      49561 * n4 / 161280 - 179 * n5 / 168 + 6601661 * n6 / 7257600,
      34729 * n5 / 80640 - 3418889 * n6 / 1995840,
      212378941 * n6 / 319334400};

  const double lambda = (lon_lat_deg.x - (6.0 * zone - 183)) * kDeg;  // from the central meridian
  const double tau = std::tan(lon_lat_deg.y * kDeg);
  const double sigma = std::sinh(e * std::atanh(e * tau / std::hypot(1.0, tau)));
  const double tau_conformal = tau * std::hypot(1.0, sigma) - sigma * std::hypot(1.0, tau);
  const double xi0 = std::atan2(tau_conformal, std::cos(lambda));
  const double eta0 = std::asinh(std::sin(lambda) / std::hypot(tau_conformal, std::cos(lambda)));
  double xi = xi0, eta = eta0;
  for (int j = 1; j <= 6; ++j) {
    xi += alpha[size_t(j - 1)] * std::sin(2 * j * xi0) * std::cosh(2 * j * eta0);
    eta += alpha[size_t(j - 1)] * std::cos(2 * j * xi0) * std::sinh(2 * j * eta0);
  }
  return {500000.0 + k0 * A * eta, (south ? 10000000.0 : 0.0) + k0 * A * xi};
}

Vec2 convert(Vec2 p, const Crs& from, const Crs& to) {
  if (from == to) return p;
  if (from.kind == Crs::Kind::wgs84_geographic && to.kind == Crs::Kind::wgs84_utm)
    return wgs84_to_utm(p, to.zone, to.south);
  fail("cannot convert map coordinates from EPSG:{} to EPSG:{}", from.epsg(), to.epsg());
}

}  // namespace sgdrive
