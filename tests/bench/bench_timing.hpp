#pragma once
// Timing helper shared by the benchmark drivers: wall and CPU seconds of the fastest of
// `repeat` runs.
#include <chrono>
#include <ctime>

namespace sylva::bench {

struct Timing {
  double wall = 1e300, cpu = 0;  ///< seconds; cpu = process CPU time of the fastest run
};

template <class F>
Timing best_of(int repeat, F&& f) {
  Timing t;
  for (int r = 0; r < repeat; ++r) {
    const auto w0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    f();
    const double w = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    const double c = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    if (w < t.wall) t = {w, c};
  }
  return t;
}

}  // namespace sylva::bench
