// The run directory of `dmcf train` (internal to src/train): RUN/config.yaml, RUN/metrics.csv,
// RUN/checkpoints/iter-*.pt with the training state, and RUN/model.
#pragma once

#include <torch/optim/adam.h>
#include <torch/serialize.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "config/config.h"
#include "models/step_model.h"

namespace dmcf::train {

// Checkpoints: RUN/checkpoints/iter-00001000.pt with the iteration, the parameters and Adam's state.
std::filesystem::path checkpoint_path(const std::filesystem::path& run, int64_t iteration);
// The checkpoints in `run`, oldest first.
std::vector<std::filesystem::path> checkpoints(const std::filesystem::path& run);

// The training state: the iteration, the parameters, Adam's state and the number of processes that trained.
torch::serialize::OutputArchive state_archive(int64_t iteration, int world_size, StepModel& model,
                                              torch::optim::Adam& optimizer);
// Writes the checkpoint of `iteration` and keeps the newest `keep`.
void save_checkpoint(const std::filesystem::path& run, int64_t iteration, int world_size, StepModel& model,
                     torch::optim::Adam& optimizer, int64_t keep);
// Restores the state (`what` names its source in errors); checkpoints from before world_size count as 1.
int64_t load_state(torch::serialize::InputArchive& archive, const std::string& what, int world_size,
                   StepModel& model, torch::optim::Adam& optimizer);
int64_t load_checkpoint(const std::filesystem::path& path, int world_size, StepModel& model,
                        torch::optim::Adam& optimizer);

// Opens the run directory (rank 0): a fresh run refuses a directory with checkpoints; --resume (`resume`)
// checks the config against RUN/config.yaml and restores the last checkpoint. Writes config.yaml (the
// effective config) and metrics.csv (with the rows up to the resumed iteration) and opens `csv` on it for
// appending. Returns the iteration training starts from.
int64_t open_run(const std::filesystem::path& out, bool resume, const config::Config& config, int world_size,
                 StepModel& model, torch::optim::Adam& optimizer, std::ofstream& csv);

// RUN/model: the model file of the trained model with its effective config.
std::filesystem::path write_model_file(const std::filesystem::path& out, const config::Config& config,
                                       StepModel& model);

}  // namespace dmcf::train
