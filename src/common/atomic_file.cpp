#include "common/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/error.h"

namespace sgdrive {

AtomicPath::AtomicPath(std::string target)
    : target_(std::move(target)), temp_(target_ + ".tmp-" + std::to_string(getpid())) {
  std::filesystem::path parent = std::filesystem::path(target_).parent_path();
  std::error_code ec;
  if (!parent.empty()) std::filesystem::create_directories(parent, ec);
  std::filesystem::remove(temp_, ec);
}

AtomicPath::~AtomicPath() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(temp_, ec);
  }
}

void AtomicPath::commit() {
  int fd = ::open(temp_.c_str(), O_RDONLY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
  if (std::rename(temp_.c_str(), target_.c_str()) != 0)
    fail("{}: cannot write file ({})", target_, std::strerror(errno));
  committed_ = true;
}

void write_file_atomic(const std::string& path, std::string_view content) {
  AtomicPath out(path);
  {
    std::ofstream f(out.temp_path(), std::ios::binary);
    if (!f) fail("{}: cannot create file ({})", path, std::strerror(errno));
    f.write(content.data(), static_cast<std::streamsize>(content.size()));
    if (!f) fail("{}: write failed ({})", path, std::strerror(errno));
  }
  out.commit();
}

void append_line(const std::string& path, std::string_view line) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) fail("{}: cannot open for appending ({})", path, std::strerror(errno));
  const off_t before = ::lseek(fd, 0, SEEK_END);
  const ssize_t written = ::write(fd, line.data(), line.size());
  if (written != ssize_t(line.size())) {
    const std::string why = written < 0 ? std::strerror(errno) : "no space left";
    const bool restored = written <= 0 || ::ftruncate(fd, before) == 0;  // take back a partial line
    ::close(fd);
    fail("{}: cannot write{} ({})", path, restored ? "" : "; its last line is cut", why);
  }
  ::close(fd);
}

std::string read_file(const std::string& path) {
  std::error_code error;  // a FIFO or a device would block or never end: only plain files are read
  const auto status = std::filesystem::status(path, error);
  if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status))
    fail("{}: not a regular file", path);
  std::ifstream f(path, std::ios::binary);
  if (!f) fail("{}: cannot open file", path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

void require_distinct_outputs(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs) {
  for (const NamedPath& out : outputs)
    for (const NamedPath& in : inputs) {
      std::error_code error;  // a path that does not exist is no file to overwrite
      require(in.path.empty() || !std::filesystem::equivalent(out.path, in.path, error),
              "{} '{}' would overwrite {} '{}'", out.option, out.path, in.option, in.path);
    }
}

}  // namespace sgdrive
