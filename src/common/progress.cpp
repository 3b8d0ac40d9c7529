#include "common/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace sgdrive {

bool Progress::enabled() { return isatty(fileno(stderr)) && std::getenv("SGDRIVE_QUIET") == nullptr; }

Progress::Progress(std::string label, size_t total, std::string unit)
    : label_(std::move(label)), unit_(std::move(unit)), total_(total),
      start_(std::chrono::steady_clock::now()), last_draw_(start_), enabled_(enabled()) {}

Progress::~Progress() { finish(); }

double Progress::elapsed_seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::advance(size_t n) {
  done_ += n;
  if (!enabled_) return;
  auto now = std::chrono::steady_clock::now();
  std::lock_guard<std::mutex> lock(mutex_);
  if (now - last_draw_ < std::chrono::milliseconds(200) && done_ < total_) return;
  last_draw_ = now;
  draw(false);
}

void Progress::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  if (enabled_) draw(true);
}

void Progress::draw(bool final) {
  double elapsed = elapsed_seconds();
  size_t done = done_;
  double rate = elapsed > 0 ? done / elapsed : 0.0;
  std::string eta = (rate > 0 && done < total_) ? format_duration((total_ - done) / rate) : "-";
  std::fprintf(stderr, "\r\033[K%s  %zu/%zu %s  %.1f/s  %s %s", label_.c_str(), done, total_,
               unit_.c_str(), rate, final ? "took" : "ETA",
               final ? format_duration(elapsed).c_str() : eta.c_str());
  if (final) std::fputc('\n', stderr);
  std::fflush(stderr);
}

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds)) return "-";
  if (seconds < 60) return fmt::format("{:.1f}s", seconds);
  auto s = static_cast<long>(seconds);
  if (s < 3600) return fmt::format("{}m{:02}s", s / 60, s % 60);
  return fmt::format("{}h{:02}m", s / 3600, (s / 60) % 60);
}

}  // namespace sgdrive
