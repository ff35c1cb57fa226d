// Timing helpers for the perf subcommands: wall-clock medians over repeated runs of the real path.
#pragma once

#include <algorithm>
#include <chrono>
#include <ctime>
#include <vector>

namespace saccade::bench {

// Runs fn `warmup` times untimed, then `reps` times; returns each run's milliseconds.
template <typename Fn>
std::vector<double> timeRuns(int warmup, int reps, Fn&& fn) {
  for (int i = 0; i < warmup; ++i) fn();
  std::vector<double> ms;
  ms.reserve(static_cast<std::size_t>(reps));
  for (int i = 0; i < reps; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    fn();
    const auto t1 = std::chrono::steady_clock::now();
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  return ms;
}

// Like timeRuns, but the calling thread's CPU time (CLOCK_THREAD_CPUTIME_ID), which a loaded,
// shared machine does not inflate by preemption. Only meaningful for single-threaded work.
template <typename Fn>
std::vector<double> cpuRuns(int warmup, int reps, Fn&& fn) {
  for (int i = 0; i < warmup; ++i) fn();
  std::vector<double> ms;
  ms.reserve(static_cast<std::size_t>(reps));
  for (int i = 0; i < reps; ++i) {
    timespec a{}, b{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &a);
    fn();
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &b);
    ms.push_back((b.tv_sec - a.tv_sec) * 1e3 + (b.tv_nsec - a.tv_nsec) * 1e-6);
  }
  return ms;
}

inline double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = p * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(pos);
  const auto hi = std::min(lo + 1, v.size() - 1);
  const double frac = pos - static_cast<double>(lo);
  return v[lo] * (1.0 - frac) + v[hi] * frac;
}
inline double median(std::vector<double> v) { return percentile(std::move(v), 0.5); }

}  // namespace saccade::bench
