#pragma once
// Progress lines for the long stages of a run (relaxation, spectra, pulse):
//   pulse:  40 % (0.6 of 1.5 ms), 3.1 s elapsed, ~4.6 s left
// printed to stderr on the first update, then at most every `interval`
// seconds, and once at the end, so a log stays short.  A disabled Progress prints nothing.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>

namespace grainwave {

/// Thins out a solver's fraction-done callback: nondecreasing fractions, a
/// call only after a step of at least `step` (so at most ~1/step calls), 1.0
/// exactly once, by done().  An empty callback makes every call a no-op.
class ProgressThrottle {
 public:
  explicit ProgressThrottle(std::function<void(double)> f, double step = 0.02) : f_(std::move(f)), step_(step) {}
  void operator()(double x) {
    if (!f_ || done_) return;
    x = std::clamp(x, 0.0, 0.99);
    if (last_ >= 0.0 && x < last_ + step_) return;
    last_ = x;
    f_(x);
  }
  void done() {
    if (!f_ || done_) return;
    done_ = true;
    f_(1.0);
  }
  explicit operator bool() const { return bool(f_); }

 private:
  std::function<void(double)> f_;
  double step_;
  double last_ = -1.0;
  bool done_ = false;
};

/// A stage's progress line on stderr (see the top of this file).
class Progress {
 public:
  Progress(std::string label, bool enabled, double interval_s = 5.0)
      : label_(std::move(label)), enabled_(enabled), interval_(interval_s) {}

  /// Report that `fraction` (0..1) of the stage is done; `detail` is
  /// appended in parentheses when not empty.
  void update(double fraction, const std::string& detail = "") {
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const bool done = fraction >= 1.0;
    if (!done && started_ && elapsed - last_ < interval_) return;  // the first call always prints
    if (done && finished_) return;
    started_ = true;
    last_ = elapsed;
    finished_ = done;
    std::string line = label_ + ": " + std::to_string(int(100 * std::min(fraction, 1.0))) + " %";
    if (!detail.empty()) line += " (" + detail + ")";
    char tail[96];
    if (done || fraction <= 0)
      std::snprintf(tail, sizeof tail, ", %.1f s elapsed", elapsed);
    else
      std::snprintf(tail, sizeof tail, ", %.1f s elapsed, ~%.1f s left", elapsed, elapsed * (1 - fraction) / fraction);
    std::fprintf(stderr, "%s%s\n", line.c_str(), tail);
  }

  /// A callback for the solvers that report a fraction only.
  std::function<void(double)> callback() {
    if (!enabled_) return {};
    return [this](double f) { update(f); };
  }

 private:
  std::string label_;
  bool enabled_;
  double interval_;
  double last_ = 0.0;
  bool started_ = false, finished_ = false;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace grainwave
