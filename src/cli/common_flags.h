// The flags that `dmcf rollout` and `dmcf evaluate` share, declared on the commands' parser.
#pragma once

#include <string>

#include "cli/arguments.h"
#include "eval/rollout.h"

namespace dmcf::cli {

struct CommonFlags {
  std::string data, split = "test", out;
  eval::RolloutOptions rollout;
  int threads = 0;  // 0: one per core
};

// --data, --split, --out (--data and --out required), --steps, --trajectories, --gravity, --noise,
// --subsample, --seed, --threads.
void add_common_flags(ArgParser& p, CommonFlags& f);

// Their usage lines.
extern const char* const kCommonFlagsHelp;

}  // namespace dmcf::cli
