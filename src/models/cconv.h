// The CConv baseline (Ummenhofer et al., ICLR 2020; shared/reference/dmcf.md 5): continuous convolutions
// over the fluid with an obstacle branch, a position correction added after a trapezoidal advection. Its
// corrections do not sum to zero: it is the contrast to DMCF's antisymmetric output.
#pragma once

#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include <vector>

#include "models/cconv_options.h"
#include "models/step_model.h"
#include "modules/continuous_conv.h"

namespace dmcf {

class CconvImpl : public StepModel {
 public:
  explicit CconvImpl(CconvOptions options);

  StepResult step(const SceneState& s) override;
  int dim() const override { return options.dim; }
  double dt() const override { return options.dt; }
  double radius() const override { return options.radius; }

  const CconvOptions options;

 private:
  ContinuousConv conv0_fluid_{nullptr}, conv0_obstacle_{nullptr};
  torch::nn::Linear dense0_{nullptr};
  std::vector<ContinuousConv> convs_;      // conv1..
  std::vector<torch::nn::Linear> denses_;  // dense1..
};
TORCH_MODULE(Cconv);

}  // namespace dmcf
