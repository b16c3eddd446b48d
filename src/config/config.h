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
  std::string file;  // where it was read from (for messages)
  std::string text;  // the YAML it was parsed from, kept so that a model file can carry its config
  ModelConfig model;
};

// Reads and checks a config file; errors name the file, line and key (unknown keys: the nearest valid one).
Config load_config(const std::string& path);
// The same for YAML text; `name` stands for the file in messages.
Config parse_config(const std::string& text, const std::string& name);

}  // namespace dmcf::config
