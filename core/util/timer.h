// Wall-clock and memory figures for run reports (run.json) and benchmarks.
#pragma once

#include <chrono>
#include <map>
#include <string>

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

// Seconds spent per named stage, summed over calls.
class StageTimes {
 public:
  void Add(const std::string& stage, double seconds) { seconds_[stage] += seconds; }
  const std::map<std::string, double>& seconds() const { return seconds_; }

 private:
  std::map<std::string, double> seconds_;
};

// Peak resident set size of this process so far, in bytes (from getrusage).
long PeakResidentBytes();

}  // namespace hair4d
