#include <torch/version.h>

#include <cstdio>

#include "cli/commands.h"

namespace dmcf::cli {

int cmd_version(const Args&) {
  std::printf("dmcf 0.1.0 (LibTorch %s)\n", TORCH_VERSION);
  return 0;
}

}  // namespace dmcf::cli
