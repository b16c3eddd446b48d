// The timing every benchmark program reports: the median wall time of repeated runs after warm-up.
#pragma once

#include <algorithm>
#include <chrono>
#include <functional>
#include <utility>
#include <vector>

namespace dmcf::bench {

// The median of a non-empty sample (the upper one of an even count).
inline double median(std::vector<double> t) {
  std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
  return t[t.size() / 2];
}

// Median wall time in ms of fn over `reps` runs (at least 1) after two warm-up runs.
inline double median_ms(const std::function<void()>& fn, int reps) {
  fn();
  fn();
  std::vector<double> t;
  for (int i = 0; i < std::max(reps, 1); ++i) {
    const auto a = std::chrono::steady_clock::now();
    fn();
    t.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a).count());
  }
  return median(std::move(t));
}

}  // namespace dmcf::bench
