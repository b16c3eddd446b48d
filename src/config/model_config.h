// The `model` section of a config: which network (model.name) and its hyperparameters.
#pragma once

#include <string>

#include "config/yaml_reader.h"
#include "models/dmcf_options.h"

namespace dmcf::config {

struct ModelConfig {
  std::string name = "dmcf";
  DmcfOptions dmcf;
};

// Reads the model section `n` (a map); errors through `r` name the file, line and key.
void read_model(const YamlReader& r, const YAML::Node& n, ModelConfig& m);

}  // namespace dmcf::config
