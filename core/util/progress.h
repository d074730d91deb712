// Progress and messages for long work. One reporter per run; stages receive it
// as a callback, never through a global. Progress goes to stderr so stdout stays
// clean for results; on a terminal it redraws one line, otherwise it prints
// a line every few percent.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace hair4d {

class Progress {
 public:
  // `label` names the work ("render", "reconstruct"); `total` is the number of steps.
  Progress(std::string label, int total, bool quiet = false);
  ~Progress();

  // Marks `done` of `total` steps finished; `detail` is shown after the count.
  void Update(int done, const std::string& detail = "");
  // Ends the line with a final summary.
  void Finish(const std::string& detail = "");

 private:
  std::string label_;
  int total_;
  bool quiet_;
  bool tty_;
  bool finished_ = false;
  int last_printed_percent_ = -100;
  std::chrono::steady_clock::time_point start_;
};

// Prints "warning: <text>" to stderr.
void Warn(const std::string& text);
// Prints "<text>" to stderr unless quiet.
void Info(const std::string& text);

}  // namespace hair4d
