// A one-line progress bar on stderr for long commands (simulate, run, sweep): redrawn in place
// when stderr is a terminal, otherwise printed at most every 10 % so logs stay short.
#pragma once

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace evlink::cli {

class ProgressBar {
 public:
  explicit ProgressBar(bool enabled) : enabled_(enabled), tty_(::isatty(STDERR_FILENO) != 0) {}

  /// fraction in [0, 1]; `what` is appended (e.g. "12/30 runs, ETA 1m20s").
  void update(double fraction, const std::string& what) {
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    if (tty_) {
      if (fraction < 1.0 && now - last_ < std::chrono::milliseconds(100)) return;
      const int width = 30;
      const int filled = static_cast<int>(fraction * width + 0.5);
      std::fprintf(stderr, "\r[%s%s] %5.1f %% %s\033[K", std::string(static_cast<std::size_t>(filled), '#').c_str(),
                   std::string(static_cast<std::size_t>(width - filled), ' ').c_str(), 100.0 * fraction, what.c_str());
      drawn_ = true;
    } else {
      const int decile = static_cast<int>(fraction * 10.0);
      if (decile <= last_decile_) return;
      last_decile_ = decile;
      std::fprintf(stderr, "%5.1f %% %s\n", 100.0 * fraction, what.c_str());
    }
    last_ = now;
  }
  /// Ends the line (call before printing anything else).
  void done() {
    if (drawn_) std::fputc('\n', stderr);
    drawn_ = false;
  }

  static std::string duration(double s) {
    char b[32];
    if (s < 60) {
      std::snprintf(b, sizeof b, "%.0fs", s);
    } else if (s < 3600) {
      std::snprintf(b, sizeof b, "%dm%02ds", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
    } else {
      std::snprintf(b, sizeof b, "%dh%02dm", static_cast<int>(s) / 3600, (static_cast<int>(s) / 60) % 60);
    }
    return b;
  }

 private:
  bool enabled_;
  bool tty_;
  bool drawn_ = false;
  int last_decile_ = -1;
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace evlink::cli
