// Model files (what `--model M` reads): one torch archive holding the config text the model was built from
// and its parameters, so that a file is usable on its own.
#pragma once

#include <string>

#include "config/config.h"
#include "models/dmcf.h"

namespace dmcf {

struct LoadedModel {
  config::Config config;
  Dmcf model{nullptr};
};

// The model a config describes, with freshly initialised parameters. Structural errors name the config file.
Dmcf build_model(const config::Config& config);

// Writes atomically: a temporary file beside `path`, renamed when complete.
void save_model(const std::string& path, const config::Config& config, DmcfImpl& model);

// Errors name the file (not a model file, or a config/parameter mismatch).
LoadedModel load_model(const std::string& path);

}  // namespace dmcf
