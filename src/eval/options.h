// Command-line flags that `dmcf rollout` and `dmcf evaluate` share, parsed one way.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "eval/rollout.h"

namespace dmcf::eval {

// A bad flag value; the commands print it with their usage and exit 2.
struct UsageError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

struct CommonFlags {
  std::string data, split = "test", out;
  RolloutOptions rollout;
  int threads = 0;  // 0: one per core
};

// When args[i] is one of the shared flags (--data, --split, --out, --steps, --trajectories, --gravity, --noise,
// --subsample, --seed, --threads), stores its value, advances i past it and returns true. Throws UsageError for
// a missing or malformed value.
bool parse_common_flag(const std::vector<std::string>& args, std::size_t& i, CommonFlags& flags);

// The usage lines of the shared flags.
extern const char* const kCommonFlagsHelp;

int64_t parse_integer(const std::string& flag, const std::string& text, int64_t min);
double parse_number(const std::string& flag, const std::string& text);

}  // namespace dmcf::eval
