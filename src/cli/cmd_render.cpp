// PLACEHOLDER while being written; replaced by its owner.
#include <stdexcept>

#include "cli/commands.h"

namespace dmcf::cli {

int cmd_render(const Args&) { throw std::runtime_error("dmcf render: not built yet"); }

}  // namespace dmcf::cli
