// Files appear complete or not at all: content goes to "<path>.tmp-<pid>" in the same folder,
// then is renamed over the target. A killed writer leaves at most a stray temp file.
#pragma once

#include <string>
#include <string_view>

namespace sgdrive {

void write_file_atomic(const std::string& path, std::string_view content);

// For writers that need a path of their own (SQLite, image libraries): write to temp_path(),
// then commit(). Destroying an uncommitted AtomicPath removes the temp file.
class AtomicPath {
 public:
  explicit AtomicPath(std::string target);
  ~AtomicPath();
  AtomicPath(const AtomicPath&) = delete;
  AtomicPath& operator=(const AtomicPath&) = delete;

  const std::string& temp_path() const { return temp_; }
  const std::string& target() const { return target_; }
  void commit();

 private:
  std::string target_, temp_;
  bool committed_ = false;
};

std::string read_file(const std::string& path);

}  // namespace sgdrive
