#include "data/progress.h"

#include <unistd.h>

#include <cstdio>

namespace dmcf::data {

Progress::Progress(bool enabled) : enabled_(enabled), start_(Clock::now()), last_(start_) {}

Progress::~Progress() { finish(); }

bool Progress::stderr_is_terminal() { return ::isatty(STDERR_FILENO) == 1; }

void Progress::update(const std::string& label, std::uint64_t done, std::uint64_t total) {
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
  std::fprintf(stderr, "\r%-6s [%s] %5.1f%% %8.1f MB %7.1f MB/s ETA %4.0f s ", label.c_str(), bar, 100 * frac,
               double(done) / 1e6, rate / 1e6, eta);
  std::fflush(stderr);
  drawn_ = true;
}

void Progress::finish() {
  if (!drawn_) return;
  std::fprintf(stderr, "\r\033[K");
  std::fflush(stderr);
  drawn_ = false;
}

}  // namespace dmcf::data
