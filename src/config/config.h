// A config file (configs/*.yaml): sections `data`, `model` and `train`. Every key has the reference default
// (shared/reference/dmcf.md 2-3, WBC-SPH); an unknown key is an error naming the nearest valid one.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "config/model_config.h"

namespace dmcf::config {

struct DataConfig {
  std::string path;                  // the data set (any format); `dmcf train --data` overrides it
  std::string train_split = "train";
  std::string valid_split = "valid";
  double train_fraction = 1;         // the first fraction of the training trajectories (sample-efficiency study)
  std::vector<double> gravity;       // [dim] for data sets that carry none; empty: (0, -9.81[, 0])
  // MB of frames the trainer keeps in memory, read from disk on demand (of all ranks on one machine together);
  // unset: a quarter of the machine's memory; kCacheAll ("all"): every trajectory read into memory at the start.
  std::optional<int64_t> cache_mb;
  static constexpr int64_t kCacheAll = -1;
};

// A piecewise-constant schedule: values[k] from boundaries[k-1] on (values has one more entry).
struct Schedule {
  std::vector<double> values;
  std::vector<int64_t> boundaries;
  double at(int64_t iteration) const;
};

struct TrainConfig {
  int64_t iterations = 50000;
  int64_t batch_size = 2;
  int64_t seed = 0;
  // The learning rate: YAML gives it as lr_values and lr_boundaries, or as lr multiplied by lr_factor (0.5) at
  // each of lr_boundaries.
  Schedule lr{{1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5, 3.125e-5, 1.5625e-5}, {20000, 25000, 30000, 35000, 40000, 45000}};
  double adam_eps = 1e-6;
  Schedule window{{3, 5}, {15000}};  // rollout steps under one tape
  int64_t time_blend = 200;          // iterations over which newly added window steps fade in
  Schedule wmax{{0, 5, 10, 20}, {10000, 20000, 30000}};  // pre-rollout steps W ~ U{0..Wmax}
  double max_density_error = 0.2;    // early stop of the pre-rollout
  // Input noise. jitter (DMCF): Gaussian offsets of std noise_std per axis on the input positions of the first
  // frame. random_walk (GNS, formats.md 1.5): a random walk on the velocities of the input frames, std
  // noise_std at the last one, integrated into all input positions (the oldest frame stays exact).
  enum class Noise { Jitter, RandomWalk } noise = Noise::Jitter;
  std::optional<double> noise_std;   // unset: 0.05 * the model's finest radius (WBC-SPH: 5e-4 = 0.1 particle
                                     // radius)
  bool rotation_augmentation = false;  // random rotation about the gravity axis (y)
  double loss_fac = 1000, loss_gamma = 0.5, loss_neighbor_scale = 0.0625;
  int64_t checkpoint_every = 1000;
  int64_t keep_checkpoints = 3;
  int64_t validate_every = 1000;     // 0: never
  int64_t validation_trajectories = 2;
  int64_t validation_steps = 50;     // frames rolled out per validation trajectory

  // The weight of each window step at `iteration` (the window's length is the vector's size): 1, except steps
  // added at the last window boundary b, which fade in: clip(a - k / diff, 0, 1), a = (iteration - b + 1) /
  // time_blend, k = 0.. the index among the diff added steps.
  std::vector<double> step_weights(int64_t iteration) const;
};

struct Config {
  std::string file;  // where it was read from (for messages)
  std::string text;  // the effective YAML (file + overrides), kept so that a model file can carry its config
  DataConfig data;
  ModelConfig model;
  TrainConfig train;
};

// Reads and checks a config file; `overrides` are "a.b=value" (`--set`), applied before checking. Errors name
// the file, line and key (unknown keys: the nearest valid one).
Config load_config(const std::string& path, const std::vector<std::string>& overrides = {});
// The same for YAML text; `name` stands for the file in messages.
Config parse_config(const std::string& text, const std::string& name, const std::vector<std::string>& overrides = {});

}  // namespace dmcf::config
