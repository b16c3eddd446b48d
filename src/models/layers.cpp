#include "models/layers.h"

#include <torch/nn/init.h>
#include <torch/torch.h>

#include <vector>

namespace dmcf {

torch::nn::Linear glorot_dense(int64_t cin, int64_t cout) {
  torch::nn::Linear d(cin, cout);
  torch::NoGradGuard no_grad;
  torch::nn::init::xavier_uniform_(d->weight);
  d->bias.zero_();
  return d;
}

at::Tensor pad_to3(const at::Tensor& t) {
  if (t.size(-1) >= 3) return t;
  std::vector<int64_t> pad_shape(t.sizes().begin(), t.sizes().end());
  pad_shape.back() = 3 - t.size(-1);
  return at::cat({t, at::zeros(pad_shape, t.options())}, -1);
}

}  // namespace dmcf
