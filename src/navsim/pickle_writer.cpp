#include "navsim/pickle_writer.h"

#include <cstring>

#include "common/error.h"

namespace sgdrive::pickle {
namespace {

// Opcodes (Python's Lib/pickletools.py).
constexpr char kProto = '\x80', kStop = '.', kNone = 'N', kTrue = '\x88', kFalse = '\x89';
constexpr char kBinInt = 'J', kLong1 = '\x8a', kBinFloat = 'G', kBinUnicode = 'X', kBinBytes = 'B';
constexpr char kEmptyDict = '}', kEmptyList = ']', kMark = '(', kSetItems = 'u', kAppends = 'e', kTuple = 't';
constexpr char kGlobal = 'c', kReduce = 'R', kBuild = 'b', kNewObj = '\x81', kEmptyTuple = ')';

template <typename T>
std::string little_endian(T v) {
  std::string s(sizeof v, '\0');
  std::memcpy(s.data(), &v, sizeof v);
  return s;
}

std::string big_endian_double(double v) {
  uint64_t bits;
  std::memcpy(&bits, &v, 8);
  std::string s(8, '\0');
  for (int i = 0; i < 8; ++i) s[size_t(i)] = char(bits >> (56 - 8 * i));
  return s;
}

// UTF-8 to UTF-32 code points (the input is text sgdrive wrote or read, already valid UTF-8).
std::vector<uint32_t> code_points(const std::string& s) {
  std::vector<uint32_t> out;
  for (size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    const int n = c < 0x80 ? 1 : c < 0xE0 ? 2 : c < 0xF0 ? 3 : 4;
    uint32_t v = n == 1 ? c : c & (0x3F >> (n - 1));
    for (int k = 1; k < n && i + size_t(k) < s.size(); ++k) v = (v << 6) | (static_cast<unsigned char>(s[i + size_t(k)]) & 0x3F);
    out.push_back(v);
    i += size_t(n);
  }
  return out;
}

}  // namespace

Writer::Writer() {
  op(kProto);
  out_ += char(4);
}

void Writer::none() { op(kNone); }
void Writer::boolean(bool v) { op(v ? kTrue : kFalse); }

void Writer::integer(int64_t v) {
  if (v >= INT32_MIN && v <= INT32_MAX) {
    op(kBinInt);
    out_ += little_endian(int32_t(v));
  } else {  // LONG1: two's complement, little-endian, 8 bytes
    op(kLong1);
    out_ += char(8);
    out_ += little_endian(v);
  }
}

void Writer::real(double v) {
  op(kBinFloat);
  out_ += big_endian_double(v);
}

void Writer::string(const std::string& utf8) {
  op(kBinUnicode);
  out_ += little_endian(uint32_t(utf8.size()));
  out_ += utf8;
}

void Writer::bytes(const std::string& raw) {
  require(raw.size() <= UINT32_MAX, "pickle: a bytes object of {} bytes", raw.size());
  op(kBinBytes);
  out_ += little_endian(uint32_t(raw.size()));
  out_ += raw;
}

void Writer::begin_dict() { op(kEmptyDict), op(kMark); }
void Writer::end_dict() { op(kSetItems); }
void Writer::begin_list() { op(kEmptyList), op(kMark); }
void Writer::end_list() { op(kAppends); }
void Writer::begin_tuple() { op(kMark); }
void Writer::end_tuple() { op(kTuple); }

void Writer::global(const std::string& module, const std::string& name) {
  op(kGlobal);
  out_ += module + "\n" + name + "\n";
}

// numpy.dtype(type[1:], False, True) and its __setstate__ (version 3, byte order, no subarray,
// names or fields, element size and alignment for flexible types, flags): what numpy.dtype's
// __reduce__ gives.
void Writer::dtype(const std::string& type) {
  global("numpy", "dtype");
  begin_tuple();
  string(type.substr(1));
  boolean(false);
  boolean(true);
  end_tuple();
  op(kReduce);
  begin_tuple();
  integer(3);
  string(type.substr(0, 1));
  none(), none(), none();
  const bool unicode = type[1] == 'U';
  integer(unicode ? 4 * std::stoll(type.substr(2)) : -1);
  integer(unicode ? 4 : -1);
  integer(unicode ? 8 : 0);
  end_tuple();
  op(kBuild);
}

void Writer::array(const std::string& type, const std::vector<int64_t>& shape, const std::string& data) {
  global("numpy.core.multiarray", "_reconstruct");
  begin_tuple();
  global("numpy", "ndarray");
  begin_tuple();
  integer(0);
  end_tuple();
  bytes("b");
  end_tuple();
  op(kReduce);
  begin_tuple();  // state: (version, shape, dtype, is_fortran, data)
  integer(1);
  begin_tuple();
  for (int64_t d : shape) integer(d);
  end_tuple();
  dtype(type);
  boolean(false);
  bytes(data);
  end_tuple();
  op(kBuild);
}

template <typename T>
std::string raw_bytes(const std::vector<T>& values) {
  std::string s(values.size() * sizeof(T), '\0');
  if (!values.empty()) std::memcpy(s.data(), values.data(), s.size());
  return s;
}

void Writer::array(const std::vector<double>& values, const std::vector<int64_t>& shape) {
  array("<f8", shape, raw_bytes(values));
}
void Writer::array(const std::vector<float>& values, const std::vector<int64_t>& shape) {
  array("<f4", shape, raw_bytes(values));
}
void Writer::array(const std::vector<int64_t>& values, const std::vector<int64_t>& shape) {
  array("<i8", shape, raw_bytes(values));
}

void Writer::array(const std::vector<std::string>& values) {
  std::vector<std::vector<uint32_t>> points;
  size_t longest = 1;  // numpy.array([]) of str is '<U1'
  for (const std::string& v : values) {
    points.push_back(code_points(v));
    longest = std::max(longest, points.back().size());
  }
  std::string data;
  for (const auto& p : points) {
    for (size_t i = 0; i < longest; ++i) data += little_endian(i < p.size() ? p[i] : uint32_t(0));
  }
  array("<U" + std::to_string(longest), {int64_t(values.size())}, data);
}

void Writer::begin_object(const std::string& module, const std::string& name) {
  global(module, name);
  op(kEmptyTuple);
  op(kNewObj);
}
void Writer::end_object() { op(kBuild); }

std::string Writer::finish() {
  op(kStop);
  return std::move(out_);
}

}  // namespace sgdrive::pickle
