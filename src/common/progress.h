// Progress of long work: "label  done/total unit  rate/s  ETA". Redrawn in place on a terminal;
// when stderr is a file or a pipe (`scripts/demo > log 2>&1`), one line every kLineInterval, and
// a last one, for work that runs that long (short work stays silent, so logs stay clean).
// SGDRIVE_QUIET silences both; ranks other than 0 of a distributed job show none.
// Thread-safe: workers call advance() concurrently.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

namespace sgdrive {

class Progress {
 public:
  Progress(std::string label, size_t total, std::string unit = "items");
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void advance(size_t n = 1);
  void finish();  // draws the final line and moves to the next; idempotent
  size_t done() const { return done_; }
  double elapsed_seconds() const;

  // How progress is shown: not at all (SGDRIVE_QUIET), redrawn on a terminal, or as lines.
  enum class Mode { off, terminal, lines };
  static Mode mode();
  static constexpr std::chrono::seconds kLineInterval{10};

 private:
  void draw(bool final);

  std::string label_, unit_;
  size_t total_;
  std::atomic<size_t> done_{0};
  std::chrono::steady_clock::time_point start_, last_draw_;
  std::mutex mutex_;
  bool finished_ = false;
  Mode mode_;
};

// "1m05s", "3.2s" — used by progress and reports.
std::string format_duration(double seconds);

}  // namespace sgdrive
