// Progress of long work: "label  done/total  rate/s  ETA". Redrawn in place on a terminal,
// silent otherwise (logs stay clean). Thread-safe: workers call advance() concurrently.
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

  // Whether progress is drawn at all (stderr is a terminal and SGDRIVE_QUIET is unset).
  static bool enabled();

 private:
  void draw(bool final);

  std::string label_, unit_;
  size_t total_;
  std::atomic<size_t> done_{0};
  std::chrono::steady_clock::time_point start_, last_draw_;
  std::mutex mutex_;
  bool finished_ = false;
  bool enabled_;
};

// "1m05s", "3.2s" — used by progress and reports.
std::string format_duration(double seconds);

}  // namespace sgdrive
