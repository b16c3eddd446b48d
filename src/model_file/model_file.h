// Model files (what `--model M` reads): one torch archive holding the config text the model was built from
// and its parameters, so that a file is usable on its own.
#pragma once

#include <string>
#include <vector>

#include "config/config.h"
#include "models/step_model.h"

namespace dmcf {

struct LoadedModel {
  config::Config config;
  ModelPtr model;
};

// The model the config's model section names (model.name), with freshly initialised parameters. Structural
// errors name the config file.
ModelPtr build_model(const config::Config& config);

// Writes with output::write_file: complete or not at all, replacing `path`.
void save_model(const std::string& path, const config::Config& config, StepModel& model);

// The model with its parameters on `device` (files are device-independent: read onto the CPU, then moved).
// Errors name the file (not a model file, or a config/parameter mismatch).
LoadedModel load_model(const std::string& path, c10::Device device = c10::kCPU);

struct NamedModel {
  std::string path;             // as given
  std::string file;             // the file's name (rollout.h5's "model" attribute)
  ModelPtr model;
  std::vector<double> gravity;  // its config's data.gravity, for data without gravity (empty: -9.81 along y)
};

// A model file (load_model) or an exported TorchScript module (models/scripted_model.h), its parameters on
// `device`. Throws std::runtime_error naming the file when it is missing or neither.
NamedModel load_any_model(const std::string& path, c10::Device device = c10::kCPU);

// The evaluation label of a model file: its stem, or its directory's name when the file is called `model`
// (what `dmcf train` writes: RUN/model).
std::string default_label(const std::string& path);

}  // namespace dmcf
