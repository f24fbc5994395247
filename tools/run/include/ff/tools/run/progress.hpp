#pragma once
#include <chrono>
#include <cstdio>

#include <unistd.h>

#include "ff/tools/run/runner.hpp"

namespace ff::tools {

// Progress on stderr once a run has taken more than a second: a terminal gets a line redrawn every
// percent, a log file a line every 10 %.
class Progress {
 public:
  Progress(bool enabled, const RunSummary& s, double duration)
      : enabled_(enabled), summary_(s), duration_(duration), terminal_(isatty(fileno(stderr)) != 0),
        start_(std::chrono::steady_clock::now()) {}
  ~Progress() {
    if (shown_ && terminal_) std::fputc('\n', stderr);
  }
  void update(double t) {
    if (!enabled_) return;
    const int step = terminal_ ? 1 : 10;
    const int percent = static_cast<int>(100.0 * t / duration_ + 1e-9) / step * step;
    if (percent == last_ || elapsed() <= 1.0) return;
    std::fprintf(stderr, "%s[%s %s] %3d%%  t = %.2f / %.2f s%s", terminal_ ? "\r" : "", summary_.scenario.c_str(),
                 summary_.drive.c_str(), percent, t, duration_, terminal_ ? "" : "\n");
    shown_ = true;
    last_ = percent;
  }
  [[nodiscard]] double elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  bool enabled_;
  const RunSummary& summary_;
  double duration_;
  bool terminal_;
  std::chrono::steady_clock::time_point start_;
  bool shown_ = false;
  int last_ = -1;
};

}  // namespace ff::tools
