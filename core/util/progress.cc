#include "core/util/progress.h"

#include <unistd.h>

#include <cmath>

namespace hair4d {

Progress::Progress(std::string label, int total, bool quiet)
    : label_(std::move(label)),
      total_(total),
      quiet_(quiet),
      tty_(::isatty(::fileno(stderr)) != 0),
      start_(std::chrono::steady_clock::now()) {}

Progress::~Progress() {
  if (!finished_ && tty_ && !quiet_) std::fprintf(stderr, "\n");
}

void Progress::Update(int done, const std::string& detail) {
  if (quiet_) return;
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const int percent = total_ > 0 ? static_cast<int>(100.0 * done / total_) : 100;
  const double eta_s = done > 0 ? elapsed_s / done * (total_ - done) : 0.0;
  if (tty_) {
    std::fprintf(stderr, "\r%s: %d/%d (%d%%) %.1f s, eta %.0f s %s\033[K", label_.c_str(), done,
                 total_, percent, elapsed_s, eta_s, detail.c_str());
  } else {
    if (percent - last_printed_percent_ < 10 && done != total_) return;
    last_printed_percent_ = percent;
    std::fprintf(stderr, "%s: %d/%d (%d%%) %.1f s %s\n", label_.c_str(), done, total_, percent,
                 elapsed_s, detail.c_str());
  }
  std::fflush(stderr);
}

void Progress::Finish(const std::string& detail) {
  if (quiet_ || finished_) return;
  finished_ = true;
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::fprintf(stderr, "%s%s: done, %d steps in %.1f s %s\n", tty_ ? "\r\033[K" : "",
               label_.c_str(), total_, elapsed_s, detail.c_str());
}

void Warn(const std::string& text) { std::fprintf(stderr, "warning: %s\n", text.c_str()); }

void Info(const std::string& text) { std::fprintf(stderr, "%s\n", text.c_str()); }

}  // namespace hair4d
