// PLACEHOLDER while being written; replaced by its owner.
#include <stdexcept>

#include "cli/commands.h"

namespace dmcf::cli {

int cmd_rollout(const Args&) { throw std::runtime_error("dmcf rollout: not built yet"); }

}  // namespace dmcf::cli
