// Writes pickles that Python's pickle and numpy read as OpenScene's and NAVSIM's own files
// (docs/reference/navsim.md §1, §11.1): protocol 4 opcodes for dicts, lists, tuples, str, bytes, int, float,
// bool and None; numpy arrays as numpy 1.x pickles them (numpy.core.multiarray._reconstruct plus a
// state of shape, dtype and raw little-endian data, which numpy 2 reads too); and plain Python
// objects (dataclasses) as copyreg pickles them: class, NEWOBJ, then their __dict__.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace sgdrive::pickle {

class Writer {
 public:
  Writer();

  void none();
  void boolean(bool v);
  void integer(int64_t v);
  void real(double v);
  void string(const std::string& utf8);
  void bytes(const std::string& raw);

  // Containers: begin, write the items (for dicts: key, value, key, value, ...), end.
  void begin_dict();
  void end_dict();
  void begin_list();
  void end_list();
  void begin_tuple();
  void end_tuple();

  // Numeric arrays in C order; `dtype` is numpy's type string ("<f8", "<f4", "<i8", "|b1").
  void array(const std::string& dtype, const std::vector<int64_t>& shape, const std::string& data);
  void array(const std::vector<double>& values, const std::vector<int64_t>& shape);  // float64
  void array(const std::vector<float>& values, const std::vector<int64_t>& shape);   // float32
  void array(const std::vector<int64_t>& values, const std::vector<int64_t>& shape); // int64
  // A 1-D unicode array ("<U{longest}"), as numpy.array(list_of_str) makes.
  void array(const std::vector<std::string>& values);

  // module.name(); then write the object's __dict__ as a dict and call end_object().
  void begin_object(const std::string& module, const std::string& name);
  void end_object();

  std::string finish();  // STOP; the writer is spent afterwards

 private:
  void op(char code) { out_ += code; }
  void global(const std::string& module, const std::string& name);
  void dtype(const std::string& type);
  std::string out_;
};

}  // namespace sgdrive::pickle
