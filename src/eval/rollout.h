// Rollouts: any StepModel, a model file or an exported TorchScript file
// alike, rolled out on the scenes of a data split from the first usable ground-truth frame, fed its own
// output, and written as rollout.h5 (the layout src/render/rollout_file.h reads). The robustness protocols of
// the paper (input noise, Table 9; subsampling with scaled kernels, Table 10) are options of the rollout.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "model_file/model_file.h"
#include "models/step_model.h"
#include "scene/scene.h"

namespace dmcf::eval {

struct RolloutOptions {
  int64_t steps = -1;                 // -1: every remaining frame of each scene
  std::vector<int64_t> trajectories;  // indices within the split; empty: all
  std::vector<double> gravity;        // [dim] replaces the data's gravity; empty: keep it
  double dt = 0;                      // > 0: replaces the data's time step
  // Table 9: Gaussian input position noise with std noise_percent / 100 * the particle radius, taken as
  // model.radius() / 2 (the particle radius r for the finest search radius r0 = 2 r), per axis, one offset per
  // particle shared by all input frames (so finite-difference velocities are unchanged).
  double noise_percent = 0;
  double particle_radius = 0;         // the noise's unit; 0: model.radius() / 2
  // Table 10: keep a random fraction of the fluid particles at the start and scale the model's kernels by
  // s = (1 / subsample)^(1/dim). Done by stepping in coordinates divided by s (positions, velocities,
  // gravity and boundary) and multiplying the step's result by s: the same as scaling every length of the
  // model (kernel radii, voxel size and output scale) by s.
  double subsample = 1;
  uint64_t seed = 0;                  // noise and subsample draws, per trajectory (the same for every model)
  bool progress = false;              // a frames progress line on stderr (drawn only on a terminal)
  c10::Device device = c10::kCPU;     // where the model steps (its parameters' device); outputs come back
};

// How `model` reads a data set: in its dimension (2: DMCF files, stored 3D with z = 0, as 2D), its time step and
// gravity standing in where the data states none, options.dt replacing the data's time step.
scene::SceneOptions scene_options(const NamedModel& model, const RolloutOptions& options);

// The scenes of `split` of the data set at `path`; an empty split is "test", or the only split of a single data
// file (which is its own split).
std::vector<scene::Scene> load_scenes(const std::string& path, const std::string& split,
                                      const scene::SceneOptions& options);

// Checks that `model` can roll the scenes out: the same dimension; a time step other than the scenes' is
// reported on stderr (once) and the rollout goes on.
void check_scenes(const StepModel& model, const std::string& name, const std::vector<scene::Scene>& scenes);

// Validates the options against the scenes (trajectory indices, gravity size, steps, fractions); throws
// std::invalid_argument naming the option.
void check_options(const RolloutOptions& options, const std::vector<scene::Scene>& scenes);

struct Rollout {
  std::string group;         // "%05d": the trajectory's index within the split
  int64_t start = 0;         // the scene frame of rollout frame 0
  at::Tensor position;       // [T, M, dim] float: the kept particles in the data's order; fluid ones predicted
  at::Tensor ground_truth;   // [T, M, dim] float for the same frames; undefined when the data ends sooner
  at::Tensor particle_type;  // [M] int64
  at::Tensor fluid;          // [M] uint8
  at::Tensor boundary;       // [Nb, dim] the scene's boundary samples (Nb may be 0)
  at::Tensor gravity;        // [dim] the gravity the model was given
};

// The first frame a model reading `input_frames` frames can start from: max(first_frame, input_frames - 1).
int64_t start_frame(const scene::Scene& scene, int input_frames);

// Rolls `model` out on the selected scenes (check_options first). Non-fluid particles keep their ground truth.
std::vector<Rollout> rollout(StepModel& model, const std::vector<scene::Scene>& scenes,
                             const RolloutOptions& options, const std::string& label = "rollout");

// Writes rollout.h5 (output::write_file: complete or not at all): root attributes dt,
// dim, model; one group per rollout with position, ground_truth (when defined), particle_type, fluid, boundary.
void write_rollout_file(const std::string& path, const std::vector<Rollout>& rollouts, double dt, int dim,
                        const std::string& model_name);

}  // namespace dmcf::eval
