#include "common/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "common/rank_environment.h"

namespace sgdrive {

Progress::Mode Progress::mode() {
  if (std::getenv("SGDRIVE_QUIET") != nullptr) return Mode::off;
  if (rank_environment().rank != 0) return Mode::off;  // in a distributed job rank 0 shows the job's
  return isatty(fileno(stderr)) ? Mode::terminal : Mode::lines;
}

Progress::Progress(std::string label, size_t total, std::string unit)
    : label_(std::move(label)), unit_(std::move(unit)), total_(total),
      start_(std::chrono::steady_clock::now()), last_draw_(start_), mode_(mode()) {}

Progress::~Progress() { finish(); }

double Progress::elapsed_seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::advance(size_t n) {
  done_ += n;
  if (mode_ == Mode::off) return;
  auto now = std::chrono::steady_clock::now();
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  if (mode_ == Mode::terminal ? now - last_draw_ < std::chrono::milliseconds(200) && done_ < total_
                              : now - last_draw_ < kLineInterval)
    return;
  last_draw_ = now;
  draw(false);
}

void Progress::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  if (mode_ == Mode::terminal || (mode_ == Mode::lines && elapsed_seconds() >= kLineInterval.count())) draw(true);
}

void Progress::draw(bool final) {
  double elapsed = elapsed_seconds();
  size_t done = done_;
  double rate = elapsed > 0 ? done / elapsed : 0.0;
  std::string eta = (rate > 0 && done < total_) ? format_duration((total_ - done) / rate) : "-";
  if (mode_ == Mode::lines) std::fflush(stdout);  // a log of both streams keeps whole lines
  std::fprintf(stderr, "%s%s  %zu/%zu %s  %.1f/s  %s %s", mode_ == Mode::terminal ? "\r\033[K" : "",
               label_.c_str(), done, total_, unit_.c_str(), rate, final ? "took" : "ETA",
               final ? format_duration(elapsed).c_str() : eta.c_str());
  if (final || mode_ == Mode::lines) std::fputc('\n', stderr);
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
