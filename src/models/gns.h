// The GNS baseline (Sanchez-Gonzalez et al. 2020; shared/reference/formats.md 1.5): an encode-process-decode
// graph network over fluid and boundary nodes that predicts normalised accelerations from 6 input frames.
// It works in the data's dimension and in GNS's units (positions per step, dt = 1).
#pragma once

#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/embedding.h>
#include <torch/nn/pimpl.h>

#include <vector>

#include "models/gns_options.h"
#include "models/step_model.h"

namespace dmcf {

class GnsImpl : public StepModel {
 public:
  explicit GnsImpl(GnsOptions options);

  // Reads x_{t-5..t} (state.previous [5, N, dim] and state.positions); boundary samples are nodes of type 1
  // with a zero velocity history. a = decoder * acc_std + acc_mean, v' = (x_t - x_{t-1}) + a, x' = x_t + v';
  // StepResult velocities = (x' - x_t) / dt.
  StepResult step(const SceneState& s) override;
  int input_frames() const override { return 6; }
  int dim() const override { return options.dim; }
  double dt() const override { return options.dt; }
  double radius() const override { return options.connectivity_radius; }

  const GnsOptions options;

 private:
  int64_t node_features() const;

  torch::nn::Embedding type_embedding_{nullptr};
  torch::nn::Sequential node_encoder_{nullptr}, edge_encoder_{nullptr}, decoder_{nullptr};
  std::vector<torch::nn::Sequential> edge_processors_, node_processors_;
};
TORCH_MODULE(Gns);

}  // namespace dmcf
