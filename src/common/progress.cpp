#include "common/progress.hpp"

#include <cstdio>
#include <unistd.h>

namespace quatfeat::apps {

Progress::Progress(std::string label, std::size_t total, bool enabled)
    : label_(std::move(label)),
      total_(total),
      enabled_(enabled && total > 0),
      tty_(isatty(fileno(stderr)) != 0) {}

Progress::~Progress() { finish(); }

void Progress::advance(std::size_t n) {
  if (!enabled_) return;
  const std::size_t done = done_.fetch_add(n) + n;
  print(done, false);
}

void Progress::finish() {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  std::fprintf(stderr, "%s%s 100%% (%zu/%zu)\n", tty_ ? "\r" : "", label_.c_str(), done_.load(),
               total_);
}

void Progress::print(std::size_t done, bool final_line) {
  const int percent =
      static_cast<int>(100.0 * static_cast<double>(done) / static_cast<double>(total_));
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  const int step = tty_ ? 1 : 25;
  if (!final_line && percent / step == last_percent_ / step) return;
  last_percent_ = percent;
  if (percent >= 100) return;  // finish() prints the last line
  if (tty_) {
    std::fprintf(stderr, "\r%s %3d%% (%zu/%zu)", label_.c_str(), percent, done, total_);
  } else {
    std::fprintf(stderr, "%s %3d%% (%zu/%zu)\n", label_.c_str(), percent, done, total_);
  }
  std::fflush(stderr);
}

}  // namespace quatfeat::apps
