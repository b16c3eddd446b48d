// Autograd of dmcf::ascc: gradients for features and filters, through dmcf::ascc_backward.
#include <torch/autograd.h>
#include <torch/library.h>

#include "dmcf/ops.h"

namespace dmcf::autograd {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

class AsccFunction : public torch::autograd::Function<AsccFunction> {
 public:
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& filters, const at::Tensor& positions,
                            const at::Tensor& extents, const at::Tensor& features, const at::Tensor& neighbors_index,
                            const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits,
                            bool align_corners, const std::string& coordinate_mapping,
                            const std::string& interpolation) {
    at::AutoDispatchBelowADInplaceOrView guard;
    ctx->save_for_backward(
        {filters, positions, extents, features, neighbors_index, neighbors_importance, neighbors_row_splits});
    ctx->saved_data["align_corners"] = align_corners;
    ctx->saved_data["coordinate_mapping"] = coordinate_mapping;
    ctx->saved_data["interpolation"] = interpolation;
    return ops::ascc(filters, positions, extents, features, neighbors_index, neighbors_importance,
                     neighbors_row_splits, align_corners, coordinate_mapping, interpolation);
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const auto s = ctx->get_saved_variables();
    auto [grad_features, grad_filters] = ops::ascc_backward(
        grad_outputs[0], s[0], s[1], s[2], s[3], s[4], s[5], s[6], ctx->saved_data["align_corners"].toBool(),
        ctx->saved_data["coordinate_mapping"].toStringRef(), ctx->saved_data["interpolation"].toStringRef(),
        ctx->needs_input_grad(3), ctx->needs_input_grad(0));
    variable_list grads(10);
    grads[0] = grad_filters;
    grads[3] = grad_features;
    return grads;
  }
};

at::Tensor ascc_autograd(const at::Tensor& filters, const at::Tensor& positions, const at::Tensor& extents,
                         const at::Tensor& features, const at::Tensor& neighbors_index,
                         const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits,
                         bool align_corners, c10::string_view coordinate_mapping, c10::string_view interpolation) {
  if (!at::GradMode::is_enabled() || !(filters.requires_grad() || features.requires_grad())) {
    at::AutoDispatchBelowADInplaceOrView guard;  // no gradient to record: no graph node
    return ops::ascc(filters, positions, extents, features, neighbors_index, neighbors_importance,
                     neighbors_row_splits, align_corners, std::string(coordinate_mapping), std::string(interpolation));
  }
  return AsccFunction::apply(filters, positions, extents, features, neighbors_index, neighbors_importance,
                             neighbors_row_splits, align_corners, std::string(coordinate_mapping),
                             std::string(interpolation));
}

}  // namespace
}  // namespace dmcf::autograd

TORCH_LIBRARY_IMPL(dmcf, Autograd, m) { m.impl("ascc", dmcf::autograd::ascc_autograd); }
