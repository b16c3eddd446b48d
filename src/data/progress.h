// A progress line on stderr (bar, bytes, rate, ETA), drawn only when stderr is a terminal so that logs and
// pipes stay clean.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace dmcf::data {

class Progress {
 public:
  explicit Progress(bool enabled);
  ~Progress();
  // Redraws at most ten times a second.
  void update(const std::string& label, std::uint64_t done, std::uint64_t total);
  // Clears the line.
  void finish();

  static bool stderr_is_terminal();

 private:
  using Clock = std::chrono::steady_clock;
  bool enabled_, drawn_ = false;
  std::string label_;
  Clock::time_point start_, last_;
};

}  // namespace dmcf::data
