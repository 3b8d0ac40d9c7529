#include "navsim/pickle.h"

#include <algorithm>
#include <cstring>
#include <unordered_map>

#include "common/atomic_file.h"
#include "common/error.h"
#include "navsim/byte_reader.h"

namespace sgdrive::pickle {
namespace {

Value make(Value::Kind kind) {
  Value v;
  v.kind = kind;
  return v;
}

Value make_text(Value::Kind kind, std::string text) {
  Value v = make(kind);
  v.text = std::move(text);
  return v;
}

Value make_items(Value::Kind kind, std::vector<Value> items) {
  Value v = make(kind);
  v.items = std::make_shared<std::vector<Value>>(std::move(items));
  return v;
}

// numpy's element size of a type string such as "<f8", "|b1", "<U3" (4 bytes per character).
int64_t item_size(const std::string& dtype) {
  if (dtype.size() < 3) return -1;
  const char code = dtype[1];
  const int64_t n = std::stoll(dtype.substr(2));
  return code == 'U' ? 4 * n : n;
}

// The type string with numpy's byte order for numpy.dtype's first argument ("f8", "b1", "U2",
// "O8"): little-endian "<" for multi-byte numbers and unicode, "|" where order does not apply
// (one-byte types, bytes, void, objects). Decided here rather than by the BUILD that follows, so
// that every memoised reference to the dtype agrees. Empty for a type string not read.
std::string dtype_string(const std::string& type) {
  if (type.size() < 2 || type.size() > 8 || std::string("biufcmMOSUV").find(type[0]) == std::string::npos ||
      type.find_first_not_of("0123456789", 1) != std::string::npos)
    return "";
  if (type[0] == 'O') return "|O";
  const bool unordered = type[0] == 'S' || type[0] == 'V' || (type[0] != 'U' && type.substr(1) == "1");
  return (unordered ? "|" : "<") + type;
}

class Unpickler {
 public:
  Unpickler(const std::string& bytes, const std::string& file) : in_(bytes, file, "pickle") {}

  Value run() {
    while (true) {
      const size_t at = in_.position();
      const uint8_t op = in_.byte();
      if (op == '.') {  // STOP
        if (stack_.empty() || !marks_.empty()) error(at, "STOP with an empty stack or an open mark");
        return pop(at);
      }
      step(op, at);
    }
  }

 private:
  template <typename... Args>
  [[noreturn]] void error(size_t at, fmt::format_string<Args...> format, Args&&... args) const {
    in_.error_at(at, format, std::forward<Args>(args)...);
  }
  uint64_t little(size_t n) { return in_.unsigned_bytes(n); }  // unsigned little-endian integer of n bytes

  Value pop(size_t at) {
    if (stack_.empty() || (!marks_.empty() && stack_.size() == marks_.back())) error(at, "pop from an empty stack");
    Value v = std::move(stack_.back());
    stack_.pop_back();
    return v;
  }
  Value& top(size_t at) {
    if (stack_.empty()) error(at, "the stack is empty");
    return stack_.back();
  }
  std::vector<Value> pop_mark(size_t at) {
    if (marks_.empty()) error(at, "no mark to pop to");
    const size_t start = marks_.back();
    marks_.pop_back();
    std::vector<Value> items(std::make_move_iterator(stack_.begin() + long(start)), std::make_move_iterator(stack_.end()));
    stack_.resize(start);
    return items;
  }
  void put(uint64_t index, size_t at) { memo_[index] = top(at); }
  Value get(uint64_t index, size_t at) {
    auto it = memo_.find(index);
    if (it == memo_.end()) error(at, "memo entry {} was never stored", index);
    return it->second;
  }

  // Nesting. What Python's pickler writes completes a container before it stores it in another,
  // except for self-referencing structures, which OpenScene's logs do not have. So a container,
  // once stored, is sealed: appending to it is an error, and its depth is final. That bounds the
  // nesting (and the recursion of destroying it) and rules out cycles.
  static constexpr int kMaxDepth = 64;
  struct Seal {
    std::weak_ptr<const void> container;
    int depth = 0;
  };

  static std::shared_ptr<const void> container(const Value& v) {
    if (v.items) return v.items;
    if (v.entries) return v.entries;
    return nullptr;
  }
  // The seal of a live container, or nullptr. A seal outliving its container (a temporary tuple
  // consumed by REDUCE) is dropped here, so that a new container at the same address is open.
  const Seal* seal_of(const std::shared_ptr<const void>& c) {
    if (c == nullptr) return nullptr;
    auto it = sealed_.find(c.get());
    if (it == sealed_.end()) return nullptr;
    if (it->second.container.expired()) {
      sealed_.erase(it);
      return nullptr;
    }
    return &it->second;
  }
  int depth(const Value& v) {  // of a sealed container or a scalar
    const std::shared_ptr<const void> c = container(v);
    if (c == nullptr) return 0;
    const Seal* seal = seal_of(c);
    return seal ? seal->depth : 1;
  }
  // Seals `child` as it goes into a container; its children are sealed already.
  void seal(const Value& child, size_t at) {
    const std::shared_ptr<const void> c = container(child);
    if (c == nullptr || seal_of(c)) return;
    int d = 1;
    if (child.items)
      for (const Value& v : *child.items) d = std::max(d, depth(v) + 1);
    if (child.entries)
      for (const auto& [k, v] : *child.entries) d = std::max({d, depth(k) + 1, depth(v) + 1});
    if (d > kMaxDepth) error(at, "containers nested deeper than {}", kMaxDepth);
    sealed_[c.get()] = {c, d};
  }
  void check_open(const Value& target, size_t at) {
    if (seal_of(container(target)))
      error(at, "a container changed after it was stored in another (recursive structures are not read)");
  }
  Value tuple(std::vector<Value> items, size_t at) {
    for (const Value& v : items) seal(v, at);
    return make_items(Value::Kind::tuple, std::move(items));
  }

  void append(Value& list, std::vector<Value> items, size_t at) {
    if (!list.is(Value::Kind::list)) error(at, "append to a {}", kind_name(list.kind));
    check_open(list, at);
    for (Value& v : items) {
      if (container(v) == container(list)) error(at, "a list appended to itself");
      seal(v, at);
      list.items->push_back(std::move(v));
    }
  }
  void set_items(Value& dict, std::vector<Value> items, size_t at) {
    if (!dict.is(Value::Kind::dict)) error(at, "setitem on a {}", kind_name(dict.kind));
    if (items.size() % 2) error(at, "an odd number of items for a dict");
    check_open(dict, at);
    for (size_t i = 0; i < items.size(); i += 2) {
      for (const Value* v : {&items[i], &items[i + 1]}) {
        if (container(*v) == container(dict)) error(at, "a dict stored in itself");
        seal(*v, at);
      }
      dict.entries->emplace_back(std::move(items[i]), std::move(items[i + 1]));
    }
  }

  Value integer(int64_t v) {
    Value r = make(Value::Kind::integer);
    r.integer = v;
    return r;
  }
  Value long_integer(uint64_t n, size_t at) {  // two's complement, little-endian, n bytes
    if (n > 8) error(at, "an integer of {} bytes does not fit 64 bits", n);
    if (n == 0) return integer(0);
    uint64_t v = little(n);
    if (n < 8 && (v >> (8 * n - 1)) & 1) v |= ~uint64_t(0) << (8 * n);  // sign-extend
    return integer(int64_t(v));
  }

  Value global(std::string module, std::string name, size_t at) {
    static const char* const kAllowed[] = {
        "numpy.core.multiarray._reconstruct", "numpy._core.multiarray._reconstruct", "numpy.ndarray",
        "numpy.dtype", "numpy.core.multiarray.scalar", "numpy._core.multiarray.scalar",
        "numpy.core.numeric._frombuffer", "numpy._core.numeric._frombuffer", "_codecs.encode"};
    const std::string full = module + "." + name;
    for (const char* allowed : kAllowed)
      if (full == allowed) return make_text(Value::Kind::global, full);
    if (is_object_class(full)) return make_text(Value::Kind::global, full);
    error(at, "global '{}' is not allowed (only numpy arrays, dtypes and scalars, and NAVSIM's Trajectory)", full);
  }

  // The dataclasses of NAVSIM's submission pickles, rebuilt as plain objects (class + __dict__).
  static bool is_object_class(const std::string& full) {
    return full == "navsim.common.dataclasses.Trajectory" ||
           full == "nuplan.planning.simulation.trajectory.trajectory_sampling.TrajectorySampling";
  }

  bool ends_with(const std::string& s, const char* suffix) const {
    const size_t n = std::strlen(suffix);
    return s.size() >= n && s.compare(s.size() - n, n, suffix) == 0;
  }

  Value array_from(const std::string& dtype, std::vector<int64_t> shape, std::string data, size_t at) {
    Value v = make(Value::Kind::array);
    v.array = std::make_shared<Array>();
    v.array->dtype = dtype;
    v.array->shape = std::move(shape);
    const int64_t size = v.array->size();
    if (size < 0) error(at, "an array shape with a negative or overflowing size");
    if (dtype == "|O") error(at, "an object array needs its elements, not a buffer");
    const int64_t width = item_size(dtype);
    if (width <= 0 || size > int64_t(data.size()) || int64_t(data.size()) != size * width)
      error(at, "array data of {} bytes for {} elements of '{}'", data.size(), size, dtype);
    v.array->data = std::move(data);
    return v;
  }

  std::vector<int64_t> shape_of(const Value& v, size_t at) {
    if (!v.is(Value::Kind::tuple)) error(at, "an array shape must be a tuple, found {}", kind_name(v.kind));
    std::vector<int64_t> shape;
    for (const Value& d : *v.items) {
      if (!d.is(Value::Kind::integer) || d.integer < 0) error(at, "an array dimension must be a non-negative int");
      shape.push_back(d.integer);
    }
    return shape;
  }

  // A numpy scalar: numpy.core.multiarray.scalar(dtype, raw bytes).
  Value scalar(const Value& dtype, const Value& raw, size_t at) {
    if (!dtype.is(Value::Kind::dtype) || !raw.is(Value::Kind::bytes)) error(at, "a numpy scalar needs a dtype and bytes");
    const std::string& t = dtype.text;
    if (item_size(t) != int64_t(raw.text.size())) error(at, "a '{}' scalar of {} bytes", t, raw.text.size());
    if (t[0] == '>') error(at, "big-endian scalar '{}' is not supported", t);
    auto bits = [&] {
      uint64_t v = 0;
      std::memcpy(&v, raw.text.data(), raw.text.size());
      return v;
    };
    if (t == "<f8" || t == "<f4") {
      Value r = make(Value::Kind::real);
      if (t == "<f8") std::memcpy(&r.real, raw.text.data(), 8);
      else {
        float f;
        std::memcpy(&f, raw.text.data(), 4);
        r.real = f;
      }
      return r;
    }
    if (t == "|b1") {
      Value r = make(Value::Kind::boolean);
      r.boolean = raw.text[0] != 0;
      return r;
    }
    if (t[1] == 'i' || t[1] == 'u') {
      uint64_t v = bits();
      const size_t n = raw.text.size();
      if (t[1] == 'i' && n < 8 && (v >> (8 * n - 1)) & 1) v |= ~uint64_t(0) << (8 * n);
      if (t[1] == 'u' && n == 8 && (v >> 63)) error(at, "a uint64 scalar above 2^63");
      return integer(int64_t(v));
    }
    error(at, "numpy scalar of type '{}' is not supported", t);
  }

  Value reduce(const Value& callable, const Value& args, size_t at) {
    if (!callable.is(Value::Kind::global)) error(at, "REDUCE on a {}, not a global", kind_name(callable.kind));
    if (!args.is(Value::Kind::tuple)) error(at, "REDUCE arguments must be a tuple");
    const std::vector<Value>& a = *args.items;
    const std::string& f = callable.text;
    auto arg = [&](size_t i, Value::Kind kind) -> const Value& {
      if (i >= a.size() || !a[i].is(kind)) error(at, "{}: argument {} must be a {}", f, i, kind_name(kind));
      return a[i];
    };
    if (f == "_codecs.encode") {  // protocol 2's bytes: encode(text, "latin1")
      const std::string& text = arg(0, Value::Kind::string).text;
      if (arg(1, Value::Kind::string).text != "latin1") error(at, "_codecs.encode with encoding '{}'", a[1].text);
      std::string out;
      for (size_t i = 0; i < text.size(); ++i) {  // UTF-8 code points below 256 → one byte each
        const uint8_t c = uint8_t(text[i]);
        if (c < 0x80) out.push_back(char(c));
        else if ((c & 0xE0) == 0xC0 && i + 1 < text.size() && c <= 0xC3) out.push_back(char(((c & 0x03) << 6) | (uint8_t(text[++i]) & 0x3F)));
        else error(at, "_codecs.encode: a character beyond latin1");
      }
      return make_text(Value::Kind::bytes, out);
    }
    if (f == "numpy.dtype") {
      const std::string& type = arg(0, Value::Kind::string).text;
      const std::string dtype = dtype_string(type);
      if (dtype.empty()) error(at, "dtype '{}' is not supported", type);
      return make_text(Value::Kind::dtype, dtype);
    }
    if (ends_with(f, "._reconstruct")) {  // an empty ndarray, filled by BUILD
      if (arg(0, Value::Kind::global).text != "numpy.ndarray") error(at, "_reconstruct of '{}'", a[0].text);
      Value v = make(Value::Kind::array);
      v.array = std::make_shared<Array>();
      return v;
    }
    if (ends_with(f, ".scalar")) return scalar(arg(0, Value::Kind::dtype), a.size() > 1 ? a[1] : Value{}, at);
    if (ends_with(f, "._frombuffer")) {  // protocol 5: _frombuffer(buffer, dtype, shape, order)
      if (a.size() != 4 || !a[0].is(Value::Kind::bytes)) error(at, "_frombuffer(buffer, dtype, shape, order) expected");
      if (arg(3, Value::Kind::string).text != "C") error(at, "_frombuffer in '{}' order is not supported", a[3].text);
      return array_from(arg(1, Value::Kind::dtype).text, shape_of(a[2], at), a[0].text, at);
    }
    error(at, "REDUCE of '{}'", f);
  }

  // BUILD: numpy's __setstate__ of a dtype (byte order) or an array (shape, dtype, data).
  void build(Value& target, const Value& state, size_t at) {
    if (target.is(Value::Kind::object)) {  // object.__setstate__: its __dict__
      if (!state.is(Value::Kind::dict)) error(at, "the state of a {} must be a dict", target.text);
      if (!target.entries->empty()) error(at, "a second BUILD of a {}", target.text);
      *target.entries = *state.entries;
      return;
    }
    if (!state.is(Value::Kind::tuple)) error(at, "BUILD state must be a tuple");
    const std::vector<Value>& s = *state.items;
    if (target.is(Value::Kind::dtype)) {  // numpy's state repeats the byte order: only check it
      if (s.size() < 2 || !s[1].is(Value::Kind::string)) error(at, "dtype state without a byte order");
      if (s[1].text == ">") error(at, "big-endian dtype '{}' is not supported", target.text);
      return;
    }
    if (!target.is(Value::Kind::array) || !target.array->shape.empty() || !target.array->dtype.empty())
      error(at, "BUILD on a {}", kind_name(target.kind));
    if (s.size() != 5 || !s[2].is(Value::Kind::dtype) || !s[3].is(Value::Kind::boolean))
      error(at, "array state must be (version, shape, dtype, is_fortran, data)");
    if (s[3].boolean) error(at, "Fortran-ordered arrays are not supported");
    const std::vector<int64_t> shape = shape_of(s[1], at);
    if (s[2].text == "|O") {
      if (!s[4].is(Value::Kind::list)) error(at, "an object array's data must be a list");
      Array& out = *target.array;
      out.dtype = "|O";
      out.shape = shape;
      out.objects = *s[4].items;
      if (out.size() != int64_t(out.objects.size())) error(at, "{} objects for an array of {} elements", out.objects.size(), out.size());
      return;
    }
    if (!s[4].is(Value::Kind::bytes)) error(at, "array data must be bytes");
    target = array_from(s[2].text, shape, s[4].text, at);
  }

  void step(uint8_t op, size_t at) {
    using K = Value::Kind;
    switch (op) {
      case 0x80: {  // PROTO
        const uint8_t v = in_.byte();
        if (v < 2 || v > 5) error(at, "pickle protocol {} (2 to 5 are read)", v);
        return;
      }
      case 0x95: little(8); return;  // FRAME: a length hint only
      case '(': marks_.push_back(stack_.size()); return;
      case 'N': stack_.push_back(make(K::none)); return;
      case 0x88: case 0x89: {
        Value v = make(K::boolean);
        v.boolean = op == 0x88;
        stack_.push_back(v);
        return;
      }
      case 'J': stack_.push_back(integer(int32_t(uint32_t(little(4))))); return;
      case 'K': stack_.push_back(integer(int64_t(little(1)))); return;
      case 'M': stack_.push_back(integer(int64_t(little(2)))); return;
      case 0x8a: stack_.push_back(long_integer(little(1), at)); return;
      case 0x8b: stack_.push_back(long_integer(little(4), at)); return;
      case 'G': {  // big-endian double
        const uint64_t bits = in_.unsigned_bytes(8, false);
        Value v = make(K::real);
        std::memcpy(&v.real, &bits, 8);
        stack_.push_back(v);
        return;
      }
      case 'X': stack_.push_back(make_text(K::string, in_.take(little(4)))); return;
      case 0x8c: stack_.push_back(make_text(K::string, in_.take(little(1)))); return;
      case 0x8d: stack_.push_back(make_text(K::string, in_.take(little(8)))); return;
      case 'B': stack_.push_back(make_text(K::bytes, in_.take(little(4)))); return;
      case 'C': stack_.push_back(make_text(K::bytes, in_.take(little(1)))); return;
      case 0x8e: case 0x96: stack_.push_back(make_text(K::bytes, in_.take(little(8)))); return;  // BINBYTES8, BYTEARRAY8
      case ']': stack_.push_back(make_items(K::list, {})); return;
      case ')': stack_.push_back(make_items(K::tuple, {})); return;
      case '}': {
        Value v = make(K::dict);
        v.entries = std::make_shared<std::vector<std::pair<Value, Value>>>();
        stack_.push_back(v);
        return;
      }
      case 't': stack_.push_back(tuple(pop_mark(at), at)); return;
      case 0x85: case 0x86: case 0x87: {  // TUPLE1..3
        const size_t n = op - 0x84;
        if (stack_.size() < n + (marks_.empty() ? 0 : marks_.back())) error(at, "TUPLE{} on a short stack", n);
        std::vector<Value> items(std::make_move_iterator(stack_.end() - long(n)), std::make_move_iterator(stack_.end()));
        stack_.resize(stack_.size() - n);
        stack_.push_back(tuple(std::move(items), at));
        return;
      }
      case 'a': {
        Value v = pop(at);
        append(top(at), {std::move(v)}, at);
        return;
      }
      case 'e': {
        std::vector<Value> items = pop_mark(at);
        append(top(at), std::move(items), at);
        return;
      }
      case 's': {
        Value value = pop(at), key = pop(at);
        set_items(top(at), {std::move(key), std::move(value)}, at);
        return;
      }
      case 'u': {
        std::vector<Value> items = pop_mark(at);
        set_items(top(at), std::move(items), at);
        return;
      }
      case 0x94: put(memo_.size(), at); return;  // MEMOIZE
      case 'q': put(little(1), at); return;
      case 'r': put(little(4), at); return;
      case 'h': stack_.push_back(get(little(1), at)); return;
      case 'j': stack_.push_back(get(little(4), at)); return;
      case 'c': {
        std::string module = in_.line();
        std::string name = in_.line();
        stack_.push_back(global(std::move(module), std::move(name), at));
        return;
      }
      case 0x93: {  // STACK_GLOBAL
        Value name = pop(at), module = pop(at);
        if (!name.is(K::string) || !module.is(K::string)) error(at, "STACK_GLOBAL needs two strings");
        stack_.push_back(global(module.text, name.text, at));
        return;
      }
      case 'R': {
        Value args = pop(at), callable = pop(at);
        stack_.push_back(reduce(callable, args, at));
        return;
      }
      case 'b': {
        Value state = pop(at);
        build(top(at), state, at);
        return;
      }
      case 0x81: {  // NEWOBJ: cls.__new__(cls, *args), for the allowed dataclasses with no args
        Value args = pop(at), cls = pop(at);
        if (!cls.is(K::global) || !is_object_class(cls.text)) error(at, "NEWOBJ of '{}'", cls.text);
        if (!args.is(K::tuple) || !args.items->empty()) error(at, "NEWOBJ of {} with arguments", cls.text);
        Value v = make_text(K::object, cls.text);
        v.entries = std::make_shared<std::vector<std::pair<Value, Value>>>();
        stack_.push_back(v);
        return;
      }
      default:
        error(at, "opcode 0x{:02x} is not one the restricted unpickler reads", op);
    }
  }

  ByteReader in_;
  std::vector<Value> stack_;
  std::vector<size_t> marks_;
  std::unordered_map<uint64_t, Value> memo_;
  std::unordered_map<const void*, Seal> sealed_;  // by container address
};

}  // namespace

int64_t Array::size() const {
  int64_t n = 1;
  for (int64_t d : shape) {
    if (d < 0 || (d > 0 && n > INT64_MAX / d)) return -1;
    n *= d;
  }
  return n;
}

const char* kind_name(Value::Kind kind) {
  static const char* const names[] = {"None", "bool", "int", "float", "str", "bytes", "list",
                                      "tuple", "dict", "ndarray", "global", "dtype", "object"};
  return names[int(kind)];
}

const std::string& Value::as_string(const std::string& what) const {
  require(kind == Kind::string, "{}: expected a str, found {}", what, kind_name(kind));
  return text;
}
int64_t Value::as_int(const std::string& what) const {
  require(kind == Kind::integer, "{}: expected an int, found {}", what, kind_name(kind));
  return integer;
}
double Value::as_double(const std::string& what) const {
  if (kind == Kind::real) return real;
  if (kind == Kind::integer) return double(integer);
  require(kind == Kind::boolean, "{}: expected a number, found {}", what, kind_name(kind));
  return boolean ? 1 : 0;
}
const std::vector<Value>& Value::as_items(const std::string& what) const {
  require(kind == Kind::list || kind == Kind::tuple, "{}: expected a list or tuple, found {}", what, kind_name(kind));
  return *items;
}
const Array& Value::as_array(const std::string& what) const {
  require(kind == Kind::array, "{}: expected an ndarray, found {}", what, kind_name(kind));
  return *array;
}
const Value* Value::find(const std::string& key) const {
  if (kind != Kind::dict && kind != Kind::object) return nullptr;
  for (const auto& [k, v] : *entries)
    if (k.kind == Kind::string && k.text == key) return &v;
  return nullptr;
}
const Value& Value::at(const std::string& key) const {
  require(kind == Kind::dict || kind == Kind::object, "key '{}': expected a dict, found {}", key, kind_name(kind));
  const Value* v = find(key);
  require(v != nullptr, "key '{}' is missing", key);
  return *v;
}

namespace {

// One element of a numeric array, by numpy type string (the arrays are little-endian or unordered).
double array_number(const Array& a, int64_t i, const std::string& what) {
  const std::string& t = a.dtype;
  const int64_t width = item_size(t);
  const char* p = a.data.data() + i * width;
  auto read = [&](auto v) {
    std::memcpy(&v, p, sizeof v);
    return double(v);
  };
  switch (t[1]) {
    case 'f':
      if (width == 8) return read(double{});
      if (width == 4) return read(float{});
      break;
    case 'i':
      if (width == 8) return read(int64_t{});
      if (width == 4) return read(int32_t{});
      if (width == 2) return read(int16_t{});
      if (width == 1) return read(int8_t{});
      break;
    case 'u':
    case 'b':
      if (width == 8) return read(uint64_t{});
      if (width == 4) return read(uint32_t{});
      if (width == 2) return read(uint16_t{});
      if (width == 1) return read(uint8_t{});
      break;
  }
  fail("{}: an array of '{}' is not numeric", what, t);
}

// UTF-32 code points to UTF-8, trailing NULs dropped (numpy pads fixed-width unicode with them).
std::string utf8_of_utf32(const char* p, int64_t chars, const std::string& what) {
  std::string out;
  for (int64_t i = 0; i < chars; ++i) {
    uint32_t c;
    std::memcpy(&c, p + 4 * i, 4);
    if (c == 0) break;
    require(c < 0x110000 && (c < 0xD800 || c > 0xDFFF), "{}: invalid code point {:#x}", what, c);
    if (c < 0x80) {
      out += char(c);
    } else if (c < 0x800) {
      out += char(0xC0 | (c >> 6)), out += char(0x80 | (c & 0x3F));
    } else if (c < 0x10000) {
      out += char(0xE0 | (c >> 12)), out += char(0x80 | ((c >> 6) & 0x3F)), out += char(0x80 | (c & 0x3F));
    } else {
      out += char(0xF0 | (c >> 18)), out += char(0x80 | ((c >> 12) & 0x3F)), out += char(0x80 | ((c >> 6) & 0x3F));
      out += char(0x80 | (c & 0x3F));
    }
  }
  return out;
}

}  // namespace

std::vector<double> numbers(const Value& v, const std::string& what, std::vector<int64_t>* shape) {
  std::vector<double> out;
  if (v.is(Value::Kind::array)) {
    const Array& a = *v.array;
    if (a.dtype == "|O") {
      for (const Value& item : a.objects) out.push_back(item.as_double(what));
    } else {
      out.reserve(size_t(a.size()));
      for (int64_t i = 0; i < a.size(); ++i) out.push_back(array_number(a, i, what));
    }
    if (shape) *shape = a.shape;
    return out;
  }
  for (const Value& item : v.as_items(what)) out.push_back(item.as_double(what));
  if (shape) *shape = {int64_t(out.size())};
  return out;
}

std::vector<std::string> strings(const Value& v, const std::string& what) {
  std::vector<std::string> out;
  if (v.is(Value::Kind::array)) {
    const Array& a = *v.array;
    if (a.dtype == "|O") {
      for (const Value& item : a.objects) out.push_back(item.as_string(what));
      return out;
    }
    if (a.size() == 0) return out;  // numpy.array([]) is a float array
    require(a.dtype[1] == 'U', "{}: an array of '{}' is not an array of strings", what, a.dtype);
    const int64_t chars = item_size(a.dtype) / 4;
    for (int64_t i = 0; i < a.size(); ++i) out.push_back(utf8_of_utf32(a.data.data() + 4 * chars * i, chars, what));
    return out;
  }
  for (const Value& item : v.as_items(what)) out.push_back(item.as_string(what));
  return out;
}

Value load(const std::string& bytes, const std::string& file) { return Unpickler(bytes, file).run(); }

Value load_file(const std::string& path) {
  return load(read_file(path), path);
}

}  // namespace sgdrive::pickle
