// A restricted unpickler for OpenScene's log pickles (docs/reference/navsim.md §11.1): pickle protocols 2 to 5,
// Python's containers and scalars, and numpy arrays, dtypes and scalars as numpy (1.x and 2.x)
// pickles them, and the two dataclasses of NAVSIM's submission pickles (docs/reference/navsim.md §1: Trajectory and
// its TrajectorySampling, read as an object: class name and __dict__). It never runs code: a global
// other than these and `_codecs.encode`, an opcode outside the set these files use, or an
// inconsistency is an Error
// naming the file, the byte offset and what was found. Nothing is allocated that the file's own
// bytes do not back (a length prefix longer than the rest of the file is an error, not a request).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace sgdrive::pickle {

struct Value;

// A numpy ndarray in C order.
struct Array {
  std::string dtype;          // numpy's type string with its byte order: "<f8", "<i8", "|b1", "|O"
  std::vector<int64_t> shape;
  std::string data;           // the raw elements of a numeric array
  std::vector<Value> objects; // the elements of an object array (dtype "|O"), row-major
  int64_t size() const;       // the number of elements
};

struct Value {
  enum class Kind { none, boolean, integer, real, string, bytes, list, tuple, dict, array, global, dtype, object };
  Kind kind = Kind::none;
  bool boolean = false;
  int64_t integer = 0;
  double real = 0;
  // string (UTF-8), bytes, a global's or an object's class "module.name", a dtype's type string
  std::string text;
  // Containers are shared, as Python's objects are: the memo and the stack see one list.
  std::shared_ptr<std::vector<Value>> items;                      // list, tuple
  std::shared_ptr<std::vector<std::pair<Value, Value>>> entries;  // dict (insertion order), object's __dict__
  std::shared_ptr<Array> array;

  bool is(Kind k) const { return kind == k; }
  // Typed access; a mismatch is an Error naming `what` and the kind found.
  const std::string& as_string(const std::string& what) const;
  int64_t as_int(const std::string& what) const;
  double as_double(const std::string& what) const;  // a float, an int or a bool
  const std::vector<Value>& as_items(const std::string& what) const;  // list or tuple
  const Array& as_array(const std::string& what) const;
  // A dict's (or an object's attribute) value under a string key; `find` gives nullptr when absent.
  const Value* find(const std::string& key) const;
  const Value& at(const std::string& key) const;
};

const char* kind_name(Value::Kind kind);

// The numbers of a list/tuple of numbers or of a numeric array (bool, int, uint, float; any shape,
// flattened in C order); `shape` receives the array's shape, or {n} for a list.
std::vector<double> numbers(const Value& v, const std::string& what, std::vector<int64_t>* shape = nullptr);
// The strings of a list/tuple of str, a unicode array ("<U8") or an object array of str.
std::vector<std::string> strings(const Value& v, const std::string& what);

// Unpickles `bytes`; `file` names the source in errors.
Value load(const std::string& bytes, const std::string& file);
Value load_file(const std::string& path);

}  // namespace sgdrive::pickle
