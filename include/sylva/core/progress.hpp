#pragma once
/// @file progress.hpp
/// @brief Progress reporting: the library takes a `ProgressFn`; tools make a
///        `StderrProgress` (TTY-aware, silenced by `--quiet`).
///
/// Library code never prints. Long work takes `ProgressFn` (fraction in [0, 1] ->
/// keep going?); returning false cancels cleanly (the algorithm throws
/// sylva::Cancelled and leaves outputs untouched). Under exec::par the function may
/// be called from a worker thread: `Progress` serialises the calls.

#include "sylva/core/error.hpp"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <functional>
#include <mutex>
#include <string>

#include <unistd.h>

namespace sylva {

/// Called with the completed fraction in [0, 1]; return false to cancel.
using ProgressFn = std::function<bool(double fraction)>;

/// Thrown when a ProgressFn asked to cancel.
class Cancelled : public Error {
public:
  Cancelled() : Error("cancelled by the progress callback") {}
};

/// Counts work units and forwards the fraction to a ProgressFn at most ~100 times,
/// thread-safe. `step(k)` may be called from any thread.
class Progress {
public:
  Progress(ProgressFn fn, std::size_t total) : fn_(std::move(fn)), total_(total == 0 ? 1 : total) {}

  /// Adds k finished units; throws Cancelled when the callback returns false.
  void step(std::size_t k = 1) {
    if (!fn_) return;
    const std::size_t before = done_.fetch_add(k, std::memory_order_relaxed);
    const std::size_t after = before + k;
    const std::size_t tick = total_ / 100 + 1;
    if (before / tick != after / tick || after >= total_) report(static_cast<double>(after) / total_);
  }
  /// Reports completion (fraction 1).
  void finish() {
    if (fn_) report(1.0);
  }
  bool cancelled() const { return cancelled_.load(); }

private:
  void report(double f) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (cancelled_) throw Cancelled();
    if (!fn_(f > 1.0 ? 1.0 : f)) {
      cancelled_ = true;
      throw Cancelled();
    }
  }
  ProgressFn fn_;
  std::size_t total_;
  std::atomic<std::size_t> done_{0};
  std::atomic<bool> cancelled_{false};
  std::mutex mutex_;
};

/// Prints `label: 42%` to stderr: on a terminal one line rewritten in place, else a
/// line every 10 %. Quiet prints nothing. Use `fn()` to pass it to the library.
class StderrProgress {
public:
  explicit StderrProgress(std::string label, bool quiet = false)
      : label_(std::move(label)), quiet_(quiet), tty_(isatty(fileno(stderr)) != 0) {}

  ProgressFn fn() {
    return [this](double f) {
      update(f);
      return true;
    };
  }
  void update(double f) {
    if (quiet_) return;
    const int pct = static_cast<int>(f * 100.0 + 1e-9);
    if (tty_) {
      if (pct == last_) return;
      std::fprintf(stderr, "\r%s: %3d%%%s", label_.c_str(), pct, pct >= 100 ? "\n" : "");
    } else {
      if (pct / 10 == last_ / 10 && last_ >= 0) return;
      std::fprintf(stderr, "%s: %d%%\n", label_.c_str(), pct);
    }
    std::fflush(stderr);
    last_ = pct;
  }
  /// Prints a message line (unless quiet).
  void message(const std::string& text) const {
    if (!quiet_) std::fprintf(stderr, "%s\n", text.c_str());
  }

private:
  std::string label_;
  bool quiet_;
  bool tty_;
  int last_ = -1;
};

}  // namespace sylva
