// The flags that `dmcf rollout` and `dmcf evaluate` share, declared on the commands' parser.
#pragma once

#include <string>

#include "cli/arguments.h"
#include "eval/rollout.h"

namespace dmcf::cli {

struct CommonFlags {
  std::string data, split, out;  // split: empty for load_scenes' default
  bool overwrite = false;
  eval::RolloutOptions rollout;
  int threads = 0;  // 0: one per core
  std::string precision = "float32";  // of the convolutions' dense products (configure_compute)
  std::string device = "auto";        // resolve_device's form
};

// --data, --split, --out (--data and --out required), --overwrite, --steps, --trajectories, --gravity,
// --noise, --subsample, --seed, --threads, --precision, --device.
void add_common_flags(ArgParser& p, CommonFlags& f);

// --precision float32|bfloat16 (configure_compute's), also for `dmcf bench`.
void add_precision_flag(ArgParser& p, std::string& precision);

// --device auto|cpu|cuda|cuda:N: its form is checked when parsed (a usage error), the device is resolved by
// resolve_device (runtime/device.h) once the command runs.
void add_device_flag(ArgParser& p, std::string& device);
extern const char* const kDeviceHelp;

// Their usage lines.
extern const char* const kCommonFlagsHelp;

}  // namespace dmcf::cli
