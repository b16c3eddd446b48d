// `dmcf train`: the DMCF training procedure (shared/reference/dmcf.md 3) for any StepModel: samples of
// consecutive frames, input noise, the Wmax pre-rollout with its density-threshold early stop, a window of
// steps under one tape with per-step weights, the neighbour-weighted loss, Adam with a piecewise-constant
// learning rate, checkpoints that resume bit-exactly, validation rollouts and a metrics CSV.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "config/config.h"
#include "data/dataset.h"
#include "models/step_model.h"
#include "scene/scene.h"
#include "scene/source.h"
#include "train/distributed.h"

namespace dmcf::train {

// L = fac * mean_i[exp(-neighbor_scale * n_i) * (|x_gt - x_pred|^2 + 1e-9)^gamma] over the fluid particles.
at::Tensor position_loss(const at::Tensor& predicted, const at::Tensor& truth, const at::Tensor& fluid_neighbors,
                         const config::TrainConfig& c);

// max_i rho_i with rho_i = sum over fluid and boundary points j within r0 of poly6(|r|^2 / r0^2), self included,
// computed where the tensors are (the operators' radius search), so that a GPU run's pre-rollout stays there.
double max_density(const at::Tensor& fluid, const at::Tensor& boundary, double r0);

// Runs up to `w` pre-rollout steps; `step()` advances the state one step and returns the density error
// E = |1 - max rho(pred) / max rho(gt)| against the matching ground-truth frame. Stops after the step whose E
// exceeds `threshold` and has grown since the previous step (the start, from ground truth, counts as 0);
// returns the steps taken (the state is kept as it is then).
int64_t pre_rollout(int64_t w, double threshold, const std::function<double()>& step);

// One training sample: a trajectory, the frame the model starts from, the pre-rollout bound W and the window.
// draw_sample picks the trajectory and its frames; `scene` is then the clip read for it, and `start` counts
// from the clip's first frame.
struct Sample {
  const scene::Scene* scene = nullptr;
  int64_t start = 0;       // ground-truth frame the (pre-)rollout starts from
  int64_t pre_steps = 0;   // W ~ U{0..Wmax}, shortened to fit the scene
  int64_t window = 1;
  std::size_t trajectory = 0;
};

// Draws a sample so that start + pre_steps + window fits the trajectory's frames (scene unset). Throws when no
// trajectory is long enough for the window (naming the shortest).
Sample draw_sample(std::mt19937_64& rng, const std::vector<scene::TrajectoryInfo>& trajectories, int64_t wmax,
                   int64_t window, int input_frames);
// The frames [first, end) a sample reads for a model with `input_frames` input frames.
std::pair<int64_t, int64_t> sample_frames(const Sample& s, int input_frames);

struct WindowLoss {
  at::Tensor loss;          // sum_n weights[n] * L_n, differentiable
  int64_t pre_steps = 0;    // pre-rollout steps actually taken
};

// The input noise of one sample (TrainConfig::noise) for a model reading `frames` input frames of n particles.
struct InputNoise {
  at::Tensor positions;   // [frames, n, dim] offsets of the input frames' positions, oldest first
  at::Tensor velocities;  // [n, dim] offset of the state's velocities (per second); undefined for jitter
};
// jitter: the last frame's offsets Gaussian with std per axis, the others 0, velocities untouched (the DMCF
// reference). random_walk: K = max(frames - 1, 1) velocity increments of std / sqrt(K) each, summed into a
// velocity noise w_1..w_K (std `std` at the last) and integrated into the positions: the oldest input frame
// keeps 0 (for frames = 1 the implied previous frame), frame k gets w_1 + ... + w_k; velocities w_K / dt.
// std 0: zero offsets (nothing is drawn).
InputNoise draw_noise(std::mt19937_64& rng, config::TrainConfig::Noise kind, double std, int frames, int64_t n,
                      int64_t dim, double dt);
// One sample of a training batch with its input noise and its rotation (augmentation; undefined without).
struct BatchItem {
  Sample sample;
  InputNoise noise;
  at::Tensor rotation;
};
// The global batch of `iteration` (batch_size samples for the iteration's window and Wmax, noise_std or 0.05 *
// the model's radius), drawn from a generator seeded by (seed, iteration): every rank and a resumed run draw
// the same batch, whatever reads the frames.
std::vector<BatchItem> draw_batch(const config::TrainConfig& c, int64_t iteration,
                                  const std::vector<scene::TrajectoryInfo>& trajectories, const StepModel& model);

// The samples rank, rank + world, ... of each iteration's batch with their clips read, the next iteration's read
// on a background thread while the current one computes.
class BatchLoader {
 public:
  struct Item {
    BatchItem item;  // item.sample.scene points into clip
    scene::Clip clip;
  };
  BatchLoader(const config::TrainConfig& c, const scene::SceneSource& source, const StepModel& model, int rank,
              int world);
  ~BatchLoader();
  // This rank's share of the batch of `iteration`; then starts reading that of iteration + 1 (below `last`).
  std::vector<Item> take(int64_t iteration, int64_t last);

 private:
  std::vector<Item> load(int64_t iteration) const;
  const config::TrainConfig& c_;
  const scene::SceneSource& source_;
  const StepModel& model_;
  int rank_, world_;
  struct Pending;
  std::unique_ptr<Pending> pending_;
};

// The frame budget of one process (data.cache_mb of the machine shared by `local_ranks`): null for "all".
std::shared_ptr<scene::FrameCache> frame_cache(const config::DataConfig& d, int local_ranks);
// Adds the noise to a state read with `frames` input frames (positions, `previous`, velocities).
void add_noise(SceneState& state, const InputNoise& noise);

// Pre-rolls (without gradient) and rolls out the window with gradient from `start` + the pre-rollout;
// `noise` (or undefined tensors) is added to the input state; `rotation` [dim, dim] (or undefined) turns the
// whole sample (augmentation). The sample's tensors go to the model's device (device_of).
WindowLoss window_loss(StepModel& model, const Sample& sample, const std::vector<double>& weights,
                       const InputNoise& noise, const config::TrainConfig& c, const at::Tensor& rotation = {});

struct RunOptions {
  std::string out;          // run directory
  bool resume = false;
  bool progress = false;    // draw a progress bar on stderr (rank 0 only)
  DistEnv dist;             // world size 1: one process, no process group
  c10::Device device = c10::kCPU;  // of the model, the optimizer's state and every sample; CUDA ranks use NCCL
};

// Trains as the config says into `run.out`; checkpoints and the model file are read onto run.device whatever
// device wrote them. The samples' frames are read on demand within data.cache_mb (frame_cache, open_source;
// other formats than HDF5 through data::hdf5_copy), the next iteration's while the current one computes.
// Returns the exit code: 0 done; 1 stopped on a non-finite loss or gradient (the last good checkpoint is kept);
// 130/143 interrupted by SIGINT/SIGTERM after writing a checkpoint.
// With run.dist.world_size W > 1 every rank draws the same global batch and computes samples rank, rank + W, ...;
// the gradients are summed across ranks (each sample's loss is already divided by the global batch size), so
// all ranks take the single-process step. Only rank 0 writes into `run.out` and logs; a signal on any rank
// stops all ranks at the same iteration; a failed or silent rank makes the others throw after the timeout.
int train(const config::Config& config, const RunOptions& run);

// A gns config with vel_mean, vel_std, acc_mean or acc_std left out gets the data set's values (GNS's
// metadata.json convention) in its effective config; other configs come back unchanged.
config::Config with_dataset_statistics(const config::Config& config, const data::Metadata& metadata);

}  // namespace dmcf::train
