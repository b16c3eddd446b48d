#include "output/progress.h"

#include <unistd.h>

#include <cstdio>
#include <utility>

namespace dmcf::output {

Progress::Progress(bool enabled, Unit unit, std::string item)
    : enabled_(enabled), unit_(unit), item_(std::move(item)), start_(Clock::now()), last_(start_) {}

Progress::~Progress() { finish(); }

bool Progress::stderr_is_terminal() { return ::isatty(STDERR_FILENO) == 1; }

void Progress::update(const std::string& label, std::uint64_t done, std::uint64_t total, const std::string& status) {
  if (!enabled_) return;
  const auto now = Clock::now();
  if (label != label_) {
    label_ = label;
    start_ = now;
  } else if (now - last_ < std::chrono::milliseconds(100)) {
    return;
  }
  last_ = now;
  const double secs = std::chrono::duration<double>(now - start_).count();
  const double frac = total ? double(done) / double(total) : 0.0;
  const double rate = secs > 0 ? double(done) / secs : 0.0;
  const double eta = rate > 0 && total > done ? double(total - done) / rate : 0.0;
  char bar[21];
  const int filled = int(frac * 20 + 0.5);
  for (int i = 0; i < 20; ++i) bar[i] = i < filled ? '#' : '.';
  bar[20] = '\0';
  char count[64];
  if (unit_ == Unit::bytes)
    std::snprintf(count, sizeof count, "%8.1f MB %7.1f MB/s", double(done) / 1e6, rate / 1e6);
  else
    std::snprintf(count, sizeof count, "%llu/%llu %6.2f %s/s", static_cast<unsigned long long>(done),
                  static_cast<unsigned long long>(total), rate, item_.c_str());
  const long e = long(eta + 0.5);
  std::fprintf(stderr, "\r\033[K%-6s [%s] %5.1f%% %s ETA %ld:%02ld:%02ld %s", label.c_str(), bar, 100 * frac, count,
               e / 3600, e / 60 % 60, e % 60, status.c_str());
  std::fflush(stderr);
  drawn_ = true;
}

void Progress::finish() {
  if (!drawn_) return;
  std::fprintf(stderr, "\r\033[K");
  std::fflush(stderr);
  drawn_ = false;
}

}  // namespace dmcf::output
