// A progress line on stderr for long runs: "label  37% (185/500)", redrawn in place on a
// terminal and printed at 25% steps otherwise (so CI logs stay short). Thread-safe.
#pragma once

#include <atomic>
#include <cstddef>
#include <mutex>
#include <string>

namespace quatfeat::apps {

class Progress {
 public:
  /// total == 0 or enabled == false: prints nothing.
  Progress(std::string label, std::size_t total, bool enabled = true);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  /// Adds n finished units.
  void advance(std::size_t n = 1);
  /// Prints the final line (also done by the destructor).
  void finish();

 private:
  void print(std::size_t done, bool final_line);

  std::string label_;
  std::size_t total_;
  bool enabled_;
  bool tty_;
  std::atomic<std::size_t> done_{0};
  std::mutex mutex_;
  int last_percent_ = -1;
  bool finished_ = false;
};

}  // namespace quatfeat::apps
