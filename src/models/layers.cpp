#include "models/layers.h"

#include <ATen/Parallel.h>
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

void add_linear_product(at::Tensor& out, const at::Tensor& x, const at::Tensor& weight) {
  const int64_t rows = out.size(0);
  const bool graph = at::GradMode::is_enabled() && (out.requires_grad() || x.requires_grad() || weight.requires_grad());
  if (graph || !out.is_cpu() || rows < 8192 || !out.is_contiguous()) {
    out.addmm_(x, weight.t());
    return;
  }
  // LibTorch 1.13's OpenMP parallel_for does not carry the caller's thread-local state (GradMode) to its
  // threads: without the guard and detached inputs a weight that requires grad would record a graph there.
  const at::Tensor xd = x.detach(), wt = weight.detach().t();
  at::parallel_for(0, rows, 4096, [&](int64_t lo, int64_t hi) {
    at::NoGradGuard no_grad;
    out.slice(0, lo, hi).addmm_(xd.slice(0, lo, hi), wt);
  });
}

at::Tensor pad_to3(const at::Tensor& t) {
  if (t.size(-1) >= 3) return t;
  std::vector<int64_t> pad_shape(t.sizes().begin(), t.sizes().end());
  pad_shape.back() = 3 - t.size(-1);
  return at::cat({t, at::zeros(pad_shape, t.options())}, -1);
}

}  // namespace dmcf
