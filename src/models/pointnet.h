// The PointNet baseline (shared/reference/dmcf.md 5): a per-particle MLP whose layers each pool their
// outputs over the particle's neighbourhood with a poly6 window; boundary samples take part as neighbours
// with a type flag. Its output is a position correction after DMCF's advection.
#pragma once

#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include <vector>

#include "models/pointnet_options.h"
#include "models/step_model.h"

namespace dmcf {

class PointnetImpl : public StepModel {
 public:
  explicit PointnetImpl(PointnetOptions options);

  // Per particle of P = [x*; boundary], with window weights w_ij = poly6(|x_j - x_i|^2 / R^2), j in P within R
  // of i, itself included:
  //   h1_i = sum_j w_ij Dense1([(x_j - x_i) / R, f_j])       f: [fluid, boundary, v*, normal(, g)], 0 if n/a
  //   h_i  = pool_j(w_ij Dense(relu(h'))_j) (+ h'_i where the widths match), pool = weighted mean (normalize)
  //          or weighted sum
  //   dx = out_scale * h_last (fluid rows); x' = x* + dx with v* = v + dt g, x* = x + dt v*.
  // The first pooling is a sum so that the inputs carry the neighbourhood's density.
  StepResult step(const SceneState& s) override;
  int dim() const override { return options.dim; }
  double dt() const override { return options.dt; }
  double radius() const override { return options.radius; }

  const PointnetOptions options;

 private:
  int64_t input_features() const { return 3 + (options.use_acc ? 11 : 8); }

  std::vector<torch::nn::Linear> denses_;
};
TORCH_MODULE(Pointnet);

}  // namespace dmcf
