#include "models/layers.h"

#include "modules/raw_loop.h"

#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>
#include <torch/nn/init.h>
#include <torch/torch.h>

#include <algorithm>
#include <initializer_list>
#include <vector>

namespace dmcf {

torch::nn::Linear glorot_dense(int64_t cin, int64_t cout) {
  torch::nn::Linear d(cin, cout);
  torch::NoGradGuard no_grad;
  torch::nn::init::xavier_uniform_(d->weight);
  d->bias.zero_();
  return d;
}

namespace {

bool records_graph(std::initializer_list<const at::Tensor*> ts) {
  if (!at::GradMode::is_enabled()) return false;
  for (const at::Tensor* t : ts)
    if (t->defined() && t->requires_grad()) return true;
  return false;
}

// Whether t may be read in a raw loop over out's values: undefined, or as out (raw_loop_fits) in its type.
bool raw_like(const at::Tensor& t, const at::Tensor& out) {
  return !t.defined() || (raw_loop_fits(t) && t.scalar_type() == out.scalar_type());
}

}  // namespace

void add_linear_product(at::Tensor& out, const at::Tensor& x, const at::Tensor& weight) {
  const int64_t rows = out.size(0);
  if (records_graph({&out, &x, &weight}) || !out.is_cpu() || rows < 8192 || !out.is_contiguous()) {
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

at::Tensor finish_layer(at::Tensor& out, const at::Tensor& bias, const at::Tensor& residual) {
  const bool raw = !records_graph({&out, &bias, &residual}) && raw_loop_fits(out) && out.dim() == 2 &&
                   raw_like(bias, out) && raw_like(residual, out) &&
                   (!bias.defined() || (bias.dim() == 1 && bias.numel() == out.size(1))) &&
                   (!residual.defined() || residual.sizes() == out.sizes());
  if (!raw) {
    if (bias.defined()) out.add_(bias);
    if (residual.defined()) out.add_(residual);
    return at::relu(out);
  }
  out.unsafeGetTensorImpl()->bump_version();  // as ATen's in-place adds: a graph that saved out sees the change
  at::Tensor activated = at::empty_like(out);
  const int64_t cols = out.size(1);
  AT_DISPATCH_FLOATING_TYPES(out.scalar_type(), "finish_layer", [&] {
    scalar_t* o = out.data_ptr<scalar_t>();
    scalar_t* a = activated.data_ptr<scalar_t>();
    const scalar_t* b = bias.defined() ? bias.data_ptr<scalar_t>() : nullptr;
    const scalar_t* r = residual.defined() ? residual.data_ptr<scalar_t>() : nullptr;
    const int64_t grain = std::max<int64_t>(1, (1 << 14) / std::max<int64_t>(cols, 1));  // rows
    at::parallel_for(0, out.size(0), grain, [&](int64_t lo, int64_t hi) {
      for (int64_t i = lo; i < hi; ++i) {
        scalar_t *oi = o + i * cols, *ai = a + i * cols;
        const scalar_t* ri = r ? r + i * cols : nullptr;
        for (int64_t c = 0; c < cols; ++c) {
          scalar_t v = oi[c];
          if (b) v = v + b[c];
          if (ri) v = v + ri[c];
          oi[c] = v;
          ai[c] = v < scalar_t(0) ? scalar_t(0) : v;  // as at::relu (max(v, 0)): NaN and -0 stay
        }
      }
    });
  });
  return activated;
}

at::Tensor pad_to3(const at::Tensor& t) {
  if (t.size(-1) >= 3) return t;
  std::vector<int64_t> pad_shape(t.sizes().begin(), t.sizes().end());
  pad_shape.back() = 3 - t.size(-1);
  return at::cat({t, at::zeros(pad_shape, t.options())}, -1);
}

}  // namespace dmcf
