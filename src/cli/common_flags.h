// The flags that `dmcf rollout` and `dmcf evaluate` share (eval::CommonFlags; their help is
// eval::kCommonFlagsHelp), declared on the commands' parser.
#pragma once

#include "cli/arguments.h"
#include "eval/options.h"

namespace dmcf::cli {

// --data and --out are required.
void add_common_flags(ArgParser& p, eval::CommonFlags& f);

}  // namespace dmcf::cli
