// Trajectories of a data set as model inputs: the fluid particles (the ones a model moves) as tensors per
// frame, the static boundary samples with normals, gravity and the time step. Every format and every model
// meets here, so the trainer, the rollout and the benchmarks read data one way.
#pragma once

#include <ATen/core/Tensor.h>

#include <string>
#include <vector>

#include "data/dataset.h"
#include "models/step_model.h"

namespace dmcf::scene {

struct Scene {
  std::string name;            // "split/00003" for messages and output groups
  int dim = 0;
  double dt = 0;               // seconds per frame
  at::Tensor positions;        // [T, N, dim] fluid particles
  at::Tensor velocities;       // [T, N, dim]; frames before first_frame hold zeros
  int64_t first_frame = 0;     // the first frame with a velocity (1 when velocities are backward differences)
  at::Tensor boundary;         // [Nb, dim] static boundary samples (and the data's static non-fluid particles)
  at::Tensor boundary_normals; // [Nb, dim]
  at::Tensor gravity;          // [dim]
  at::Tensor fluid_index;      // [N] int64: where the fluid particles sit in the data's particle order
  at::Tensor particle_type;    // [N_all] the data's type ids
  at::Tensor all_positions;    // [T, N_all, dim] every particle as the data has it (for rollout output)

  int64_t frames() const { return positions.size(0); }
  int64_t particles() const { return positions.size(1); }
  // The ground-truth state at frame t for a model that reads `input_frames` frames (t - input_frames + 1 >= 0
  // and t >= first_frame are the caller's to ensure).
  SceneState state(int64_t t, int input_frames) const;
};

// What draws of samples and checks of models need of a trajectory: its scene's shape, time step and first frame
// with a velocity, without its frames.
struct TrajectoryInfo {
  std::string name;
  int dim = 0;
  double dt = 0;
  int64_t frames = 0;
  int64_t first_frame = 0;
  int64_t particles = 0;  // fluid particles
};
TrajectoryInfo info_of(const Scene& s);

struct SceneOptions {
  std::vector<double> gravity;  // [dim] for data without gravity; empty: (0, -9.81[, 0])
  int dim = 0;                  // 2: read 3D data whose z is 0 everywhere (DMCF files) as 2D; 0: as stored
  double dt = 0;                // seconds per frame for data that states none; 0: such data is refused
  double replace_dt = 0;        // > 0: replaces the data's time step
};

// Builds a scene from one trajectory. Throws std::runtime_error naming the scene when the data cannot be stepped
// (no dt, fewer than 2 frames, no fluid particles, non-fluid particles that move, a gravity of the wrong size).
Scene make_scene(const data::Trajectory& t, const data::Metadata& md, const std::string& name,
                 const SceneOptions& options = {});

// Every trajectory of a split (the first `fraction` of them, at least one), read into memory.
// kept_trajectories(n, fraction) is how many that is of n; trajectory_name the scenes' names ("train/00003").
std::vector<Scene> load_split(const data::DataSet& ds, const std::string& split, const SceneOptions& options,
                              double fraction = 1.0);
std::size_t kept_trajectories(std::size_t n, double fraction);
std::string trajectory_name(const std::string& split, std::size_t k);

// The benchmark scene (`dmcf bench`, bench_train): n fluid particles on a square lattice at `spacing` in the
// lower-left corner of a 2D tank of side 150 spacings with 1200 wall samples (spacing / 2, normals inwards),
// moving ballistically under gravity for `frames` frames dt apart from small random velocities.
Scene tank(int64_t n, double spacing, int64_t frames, double dt);

// Throws when the model's dimension, or its time step unless `any_dt`, disagrees with the scene's (names both).
void check_compatible(const StepModel& model, const TrajectoryInfo& scene, const std::string& model_name,
                      bool any_dt = false);

// "" when the model steps the scene's dt, else a sentence naming both.
std::string dt_mismatch(const StepModel& model, const TrajectoryInfo& scene, const std::string& model_name);

// The state after a model step: the new positions and velocities, and the history shifted by one frame.
SceneState advance(const SceneState& state, const StepResult& step);

}  // namespace dmcf::scene
