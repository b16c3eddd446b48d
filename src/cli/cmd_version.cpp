#include <torch/version.h>

#include <cstdio>

#include "cli/arguments.h"
#include "cli/commands.h"
#include "runtime/device.h"

namespace dmcf::cli {

int cmd_version(const Args& args) {
  ArgParser p("dmcf version",
               "usage: dmcf version\n  prints the dmcf and LibTorch versions, and the devices LibTorch sees\n");
  if (const auto code = p.parse(args)) return *code;
  std::printf("dmcf 0.1.0 (LibTorch %s)\ndevices: %s\n", TORCH_VERSION, visible_devices().c_str());
  return 0;
}

}  // namespace dmcf::cli
