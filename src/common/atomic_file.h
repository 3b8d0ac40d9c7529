// Files appear complete or not at all: content goes to "<path>.tmp-<pid>" in the same folder,
// then is renamed over the target. A killed writer leaves at most a stray temp file.
#pragma once

#include <string>
#include <string_view>
#include <vector>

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

// Appends `line` (with its newline) in one write: a full disk or a failed write leaves the file
// as it was, never a half line (an Error naming the file).
void append_line(const std::string& path, std::string_view line);

std::string read_file(const std::string& path);

// A command's file and the option that names it, for errors ("--out 'x.csv'").
struct NamedPath {
  std::string option, path;
};
// An Error unless no output is the same file as an existing input (compared as files: the same
// inode, whatever the spelling, through links too), naming both options: a command never writes
// over what it reads.
void require_distinct_outputs(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs);

}  // namespace sgdrive
