// Wall-clock and memory figures for run reports (run.json) and benchmarks.
#pragma once

#include <chrono>

namespace hair4d {

class Timer {
 public:
  Timer() : start_(std::chrono::steady_clock::now()) {}
  double ElapsedSeconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  void Restart() { start_ = std::chrono::steady_clock::now(); }

 private:
  std::chrono::steady_clock::time_point start_;
};

// Peak resident set size of this process so far, in bytes (from getrusage).
long PeakResidentBytes();

}  // namespace hair4d
