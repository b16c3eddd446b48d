// The `model` section of a config: which network (model.name: dmcf, cconv, pointnet or gns) and its
// hyperparameters. The keys allowed depend on the name.
#pragma once

#include <string>

#include "config/yaml_reader.h"
#include "models/cconv_options.h"
#include "models/dmcf_options.h"
#include "models/gns_options.h"
#include "models/pointnet_options.h"

namespace dmcf::config {

struct ModelConfig {
  std::string name = "dmcf";
  DmcfOptions dmcf;  // the options of the named model; the others keep their defaults
  CconvOptions cconv;
  PointnetOptions pointnet;
  GnsOptions gns;
};

// Reads the model section `n` (a map); errors through `r` name the file, line and key.
void read_model(const YamlReader& r, const YAML::Node& n, ModelConfig& m);

}  // namespace dmcf::config
