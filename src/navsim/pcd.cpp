#include "navsim/pcd.h"

#include <algorithm>
#include <cstring>
#include <sstream>

#include "common/atomic_file.h"
#include "common/error.h"

namespace sgdrive {
namespace {

std::vector<std::string> words(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

int64_t integer(const std::string& text, const std::string& file, const std::string& key) {
  size_t used = 0;
  int64_t v = 0;
  try {
    v = std::stoll(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  require(used == text.size() && v >= 0, "{}: PCD header {}: '{}' is not a non-negative integer", file, key, text);
  return v;
}

// One field's element: TYPE F (float), I (signed) or U (unsigned) of SIZE bytes, little-endian.
double element(const char* p, char type, int64_t size) {
  if (type == 'F') {
    if (size == 4) {
      float f;
      std::memcpy(&f, p, 4);
      return f;
    }
    double d;
    std::memcpy(&d, p, 8);
    return d;
  }
  uint64_t bits = 0;
  std::memcpy(&bits, p, size_t(size));
  if (type == 'I' && size < 8 && (bits >> (8 * size - 1)) & 1) bits |= ~uint64_t(0) << (8 * size);
  return type == 'I' ? double(int64_t(bits)) : double(bits);
}

}  // namespace

std::optional<size_t> PointCloud::field(const std::string& name) const {
  auto it = std::find(fields.begin(), fields.end(), name);
  if (it == fields.end()) return std::nullopt;
  return size_t(it - fields.begin());
}

PointCloud parse_pcd(const std::string& bytes, const std::string& file) {
  std::vector<std::pair<std::string, std::vector<std::string>>> header;
  size_t pos = 0;
  while (true) {
    const size_t end = bytes.find('\n', pos);
    require(end != std::string::npos, "{}: PCD header ends before its DATA line", file);
    const std::vector<std::string> w = words(bytes.substr(pos, end - pos));
    pos = end + 1;
    if (w.empty() || w[0][0] == '#') continue;
    std::string key = w[0];
    std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) { return char(std::toupper(c)); });
    require(w.size() >= 2, "{}: PCD header {} has no value", file, key);
    header.emplace_back(key, std::vector<std::string>(w.begin() + 1, w.end()));
    if (key == "DATA") break;
  }
  auto value = [&](const std::string& key) -> const std::vector<std::string>& {
    for (const auto& [k, v] : header)
      if (k == key) return v;
    fail("{}: PCD header has no {} line", file, key);
  };
  PointCloud cloud;
  cloud.fields = value("FIELDS");
  const std::vector<std::string>& sizes = value("SIZE");
  const std::vector<std::string>& types = value("TYPE");
  const std::vector<std::string>& counts = value("COUNT");
  require(sizes.size() == cloud.fields.size() && types.size() == cloud.fields.size() && counts.size() == cloud.fields.size(),
          "{}: PCD header FIELDS, SIZE, TYPE and COUNT list {}, {}, {} and {} entries", file, cloud.fields.size(),
          sizes.size(), types.size(), counts.size());
  require(value("DATA")[0] == "binary", "{}: PCD header DATA is '{}', only binary is read", file, value("DATA")[0]);
  std::vector<int64_t> size(cloud.fields.size());
  int64_t row = 0;
  for (size_t j = 0; j < cloud.fields.size(); ++j) {
    require(integer(counts[j], file, "COUNT") == 1, "{}: PCD header COUNT of field {} is {}, not 1", file, cloud.fields[j], counts[j]);
    size[j] = integer(sizes[j], file, "SIZE");
    const std::string& t = types[j];
    const bool valid = t.size() == 1 && ((t[0] == 'F' && (size[j] == 4 || size[j] == 8)) ||
                                         ((t[0] == 'I' || t[0] == 'U') && (size[j] == 1 || size[j] == 2 || size[j] == 4 || size[j] == 8)));
    require(valid, "{}: PCD header field {} has TYPE {} and SIZE {}", file, cloud.fields[j], t, size[j]);
    row += size[j];
  }
  const int64_t points = integer(value("POINTS")[0], file, "POINTS");
  const size_t available = bytes.size() - pos;
  require(row > 0 && uint64_t(points) <= available / uint64_t(row),
          "{}: PCD header POINTS says {} points of {} bytes, the file holds {} bytes of data", file, points, row, available);
  cloud.points = size_t(points);
  cloud.values.reserve(cloud.points * cloud.fields.size());
  const char* data = bytes.data() + pos;
  for (size_t i = 0; i < cloud.points; ++i)
    for (size_t j = 0; j < cloud.fields.size(); ++j) {
      cloud.values.push_back(element(data, types[j][0], size[j]));
      data += size[j];
    }
  return cloud;
}

PointCloud load_pcd(const std::string& path) {
  return parse_pcd(read_file(path), path);
}

std::string pcd_binary(const std::vector<std::string>& fields, const std::vector<float>& values) {
  require(!fields.empty() && values.size() % fields.size() == 0, "PCD: {} values for {} fields", values.size(),
          fields.size());
  const size_t points = values.size() / fields.size();
  auto repeat = [&](const char* word) {
    std::string out;
    for (size_t i = 0; i < fields.size(); ++i) out += std::string(i ? " " : "") + word;
    return out;
  };
  std::string names;
  for (const std::string& f : fields) names += (names.empty() ? "" : " ") + f;
  std::string out = fmt::format(
      "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {}\nSIZE {}\nTYPE {}\nCOUNT {}\n"
      "WIDTH {}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {}\nDATA binary\n",
      names, repeat("4"), repeat("F"), repeat("1"), points, points);
  const size_t header = out.size();
  out.resize(header + values.size() * 4);
  if (!values.empty()) std::memcpy(out.data() + header, values.data(), values.size() * 4);
  return out;
}

}  // namespace sgdrive
