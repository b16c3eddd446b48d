// A config file (configs/*.yaml): the `model` section so far; `data` and `train` come with the trainer.
#pragma once

#include <string>

#include "models/dmcf_options.h"

namespace dmcf::config {

struct ModelConfig {
  std::string name = "dmcf";
  DmcfOptions dmcf;
};

struct Config {
  std::string file;
  ModelConfig model;
};

// Reads and checks a config file; errors name the file, line and key (unknown keys: the nearest valid one).
Config load_config(const std::string& path);

}  // namespace dmcf::config
