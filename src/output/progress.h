// A progress line on stderr (bar, count, rate, ETA, and a status text), drawn only when stderr is a terminal
// so that logs and pipes stay clean. Counts are bytes (shown in MB) or items (frames, iterations).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace dmcf::output {

class Progress {
 public:
  enum class Unit { bytes, items };
  explicit Progress(bool enabled, Unit unit = Unit::bytes, std::string item = "it");
  ~Progress();
  // Redraws at most ten times a second.
  void update(const std::string& label, std::uint64_t done, std::uint64_t total, const std::string& status = "");
  // Clears the line.
  void finish();

  static bool stderr_is_terminal();

 private:
  using Clock = std::chrono::steady_clock;
  bool enabled_, drawn_ = false;
  Unit unit_;
  std::string item_, label_;
  Clock::time_point start_, last_;
};

}  // namespace dmcf::output
