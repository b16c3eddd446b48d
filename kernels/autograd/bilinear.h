// Gradients of an operator that is bilinear in its filters W and features f (cconv, ascc), differentiable to
// any order. With out = A(W) f = B(f) W, the gradients for an output gradient g are df = A(W)^T g and
// dW = B(f)^T g, bilinear again, and their own gradients for incoming gradients h (of df) and H (of dW) are the
// operator and its gradients once more:
//   d/dg <h, A(W)^T g> = A(W) h = op(W, h)      d/dW <h, A(W)^T g> = B(h)^T g = dW at features h
//   d/dg <H, B(f)^T g> = B(f) H = op(H, f)      d/df <H, B(f)^T g> = A(H)^T g = df at filters H
// Each gradient is a node of its own, so a node is recorded only for what was asked; every call goes through
// the dispatcher, so each backend's kernels serve and higher orders follow.
//
// Op holds everything of one call but W, f and g (no gradient flows to it) and provides
//   static constexpr const char* kName;
//   at::Tensor apply(W, f) const;                                     the operator
//   std::tuple<at::Tensor, at::Tensor> gradients(g, W, f, bool need_features, bool need_filters) const;
//   std::vector<at::Tensor> tensors() const;  void save_settings(AutogradContext*) const;
//   static Op load(AutogradContext*, const variable_list& saved, size_t first);   tensors() from saved[first]
// and registers operator_autograd and gradients_autograd as the Autograd kernels of the operator and its
// gradient op.
#pragma once

#include <torch/autograd.h>

#include <string>
#include <tuple>
#include <vector>

#include "dmcf/ops.h"

namespace dmcf::autograd {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// set_matmul_precision("bfloat16") rounds the CPU's float32 forward products, and promises float32 gradients:
// a second derivative would take op(W, h) from those products. Refused rather than mixed.
inline void check_second_order_precision(const char* op, const at::Tensor& filters) {
  TORCH_CHECK(!(filters.is_cpu() && filters.scalar_type() == at::kFloat) || ops::matmul_precision() == "float32",
              op, ": double backward: expected matmul precision \"float32\", found \"bfloat16\" (forward products ",
              "only); call set_matmul_precision(\"float32\") before differentiating a gradient");
}

// Saves the leading tensors, then op's; load_saved returns them (the leading ones first) with op.
template <class Op>
void save_call(AutogradContext* ctx, std::vector<at::Tensor> leading, const Op& op) {
  const std::vector<at::Tensor> more = op.tensors();
  leading.insert(leading.end(), more.begin(), more.end());
  ctx->save_for_backward(leading);
  op.save_settings(ctx);
}

template <class Op>
std::pair<variable_list, Op> load_saved(AutogradContext* ctx, size_t leading) {
  variable_list saved = ctx->get_saved_variables();
  Op op = Op::load(ctx, saved, leading);
  return {std::move(saved), std::move(op)};
}

// out = op(W, f), whose backward is the gradient op (differentiable in turn through its autograd kernel).
template <class Op>
class OperatorFunction : public torch::autograd::Function<OperatorFunction<Op>> {
 public:
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& filters, const at::Tensor& features,
                            const Op& op) {
    at::AutoDispatchBelowADInplaceOrView guard;
    save_call(ctx, {filters, features}, op);
    return op.apply(filters, features);
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const auto [s, op] = load_saved<Op>(ctx, 2);
    auto [grad_features, grad_filters] =
        op.gradients(grads[0], s[0], s[1], ctx->needs_input_grad(1), ctx->needs_input_grad(0));
    return {grad_filters, grad_features, at::Tensor()};
  }
};

// The autograd kernel of an operator: no graph node when no gradient is to be recorded (about 5 us a call saved).
template <class Op>
at::Tensor operator_autograd(const Op& op, const at::Tensor& filters, const at::Tensor& features) {
  if (!at::GradMode::is_enabled() || !(filters.requires_grad() || features.requires_grad())) {
    at::AutoDispatchBelowADInplaceOrView guard;
    return op.apply(filters, features);
  }
  return OperatorFunction<Op>::apply(filters, features, op);
}

// df = A(W)^T g (f gives only its shape: df does not depend on it).
template <class Op>
class FeaturesGradient : public torch::autograd::Function<FeaturesGradient<Op>> {
 public:
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& g, const at::Tensor& filters,
                            const at::Tensor& features, const Op& op) {
    at::AutoDispatchBelowADInplaceOrView guard;
    save_call(ctx, {g, filters, features}, op);
    return std::get<0>(op.gradients(g, filters, features, true, false));
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const auto [s, op] = load_saved<Op>(ctx, 3);
    const at::Tensor& h = grads[0];
    at::Tensor grad_g, grad_filters;
    if (ctx->needs_input_grad(0)) {
      check_second_order_precision(Op::kName, s[1]);
      grad_g = op.apply(s[1], h);
    }
    if (ctx->needs_input_grad(1)) grad_filters = std::get<1>(op.gradients(s[0], s[1], h, false, true));
    return {grad_g, grad_filters, at::Tensor(), at::Tensor()};
  }
};

// dW = B(f)^T g (W gives only its shape: dW does not depend on it).
template <class Op>
class FiltersGradient : public torch::autograd::Function<FiltersGradient<Op>> {
 public:
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& g, const at::Tensor& filters,
                            const at::Tensor& features, const Op& op) {
    at::AutoDispatchBelowADInplaceOrView guard;
    save_call(ctx, {g, filters, features}, op);
    return std::get<1>(op.gradients(g, filters, features, false, true));
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const auto [s, op] = load_saved<Op>(ctx, 3);
    const at::Tensor& H = grads[0];
    at::Tensor grad_g, grad_features;
    if (ctx->needs_input_grad(0)) {
      check_second_order_precision(Op::kName, H);
      grad_g = op.apply(H, s[2]);
    }
    if (ctx->needs_input_grad(2)) grad_features = std::get<0>(op.gradients(s[0], H, s[2], true, false));
    return {grad_g, at::Tensor(), grad_features, at::Tensor()};
  }
};

// The autograd kernel of an operator's gradient op: the fused gradient kernel when nothing asks for a graph
// (every first-order backward), else the gradients as nodes of their own.
template <class Op>
std::tuple<at::Tensor, at::Tensor> gradients_autograd(const Op& op, const at::Tensor& g, const at::Tensor& filters,
                                                      const at::Tensor& features, bool need_features,
                                                      bool need_filters) {
  if (!at::GradMode::is_enabled() || !(g.requires_grad() || filters.requires_grad() || features.requires_grad())) {
    at::AutoDispatchBelowADInplaceOrView guard;
    return op.gradients(g, filters, features, need_features, need_filters);
  }
  return {need_features ? FeaturesGradient<Op>::apply(g, filters, features, op) : at::Tensor(),
          need_filters ? FiltersGradient<Op>::apply(g, filters, features, op) : at::Tensor()};
}

}  // namespace dmcf::autograd
