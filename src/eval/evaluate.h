// `dmcf evaluate`: rollouts of several models on one split, scored per frame with the paper's and
// LagrangeBench's metrics (src/metrics), averaged per trajectory and overall, written as metrics.csv,
// results.json, results.md and metrics.png.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "eval/rollout.h"

namespace dmcf::eval {

// The metric names in the order of every output: mean_distance, mse, emd, sinkhorn, chamfer, vel_kl,
// max_density_error, momentum_drift, ekin_error.
const std::vector<std::string>& metric_names();

struct MetricOptions {
  double r0 = 0;                   // the density metric's radius (the same for every model)
  int64_t emd_every = 1;           // EMD and Sinkhorn on frames f with f % every == 0, and the last frame
  int64_t sinkhorn_every = 10;     // (Sinkhorn: 3 s per frame at n = 2,300)
  int64_t sinkhorn_particles = 2000;  // at most this many fluid particles (the same random ones in pred and gt)
  uint64_t seed = 0;
};

// Per-frame values of one rollout against its ground truth, [metric][frame] in metric_names() order; NaN where
// a metric is not defined (vel_kl and ekin_error from frame 1, momentum_drift from frame 2: they need
// finite-difference velocities of the rollout frames), not evaluated (subsampled frames) or the prediction is
// not finite. Frame 0 is the ground truth. Throws std::invalid_argument without ground truth.
struct FrameMetrics {
  std::vector<std::vector<double>> values;
  bool emd_exact = true;       // every EMD frame used the exact assignment
  int64_t first_non_finite = -1;  // the first frame with a non-finite prediction, -1 if none
};
FrameMetrics frame_metrics(const Rollout& r, double dt, const MetricOptions& o);

// A trajectory's score per metric: the mean over the frames 1..T-1 where it has a value; NaN for every metric
// once the prediction is not finite (a diverged rollout has no score).
std::vector<double> trajectory_means(const FrameMetrics& m);

struct EvaluateOptions {
  std::vector<std::string> models;  // model files or exported TorchScript files
  std::vector<std::string> labels;  // one per model, or empty (default_label)
  bool advection = false;           // also the no-network baseline, labelled "advection"
  std::string data, split, out;     // split: empty for load_scenes' default
  bool overwrite = false;           // replace an existing OUT whole (else it is refused)
  RolloutOptions rollout;
  MetricOptions metrics;            // r0 = 0: the first model's radius() (else the data's connectivity radius)
};

// Loads and checks everything before writing anything; throws std::runtime_error / std::invalid_argument
// naming the file or option. Writes OUT/<label>/rollout.h5 per model and the result files into a new OUT.
void evaluate(const EvaluateOptions& options);

}  // namespace dmcf::eval
