// Autograd of dmcf::cconv: gradients for inp_features and filters (none for positions, extents, offset or
// the importances, as in the reference). The backward calls dmcf::cconv_backward through the dispatcher,
// so every backend's gradient kernel is used without code here.
#include <torch/autograd.h>
#include <torch/library.h>

#include "dmcf/ops.h"

namespace dmcf::autograd {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

class CConvFunction : public torch::autograd::Function<CConvFunction> {
 public:
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& filters, const at::Tensor& out_positions,
                            const at::Tensor& extents, const at::Tensor& offset, const at::Tensor& inp_positions,
                            const at::Tensor& inp_features, const at::Tensor& inp_importance,
                            const at::Tensor& neighbors_index, const at::Tensor& neighbors_importance,
                            const at::Tensor& neighbors_row_splits, bool align_corners,
                            const std::string& coordinate_mapping, bool normalize, const std::string& interpolation,
                            const c10::optional<at::Tensor>& corner_cells,
                            const c10::optional<at::Tensor>& corner_weights) {
    at::AutoDispatchBelowADInplaceOrView guard;
    // Optional, so not inputs of the graph (they carry no gradient); saved as undefined when absent.
    const at::Tensor cells = corner_cells.value_or(at::Tensor()), weights = corner_weights.value_or(at::Tensor());
    ctx->save_for_backward({filters, out_positions, extents, offset, inp_positions, inp_features, inp_importance,
                            neighbors_index, neighbors_importance, neighbors_row_splits, cells, weights});
    ctx->saved_data["align_corners"] = align_corners;
    ctx->saved_data["coordinate_mapping"] = coordinate_mapping;
    ctx->saved_data["normalize"] = normalize;
    ctx->saved_data["interpolation"] = interpolation;
    return ops::cconv(filters, out_positions, extents, offset, inp_positions, inp_features, inp_importance,
                      neighbors_index, neighbors_importance, neighbors_row_splits, align_corners, coordinate_mapping,
                      normalize, interpolation, {cells, weights});
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const auto s = ctx->get_saved_variables();
    auto [grad_features, grad_filters] = ops::cconv_backward(
        grad_outputs[0], s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8], s[9],
        ctx->saved_data["align_corners"].toBool(), ctx->saved_data["coordinate_mapping"].toStringRef(),
        ctx->saved_data["normalize"].toBool(), ctx->saved_data["interpolation"].toStringRef(),
        ctx->needs_input_grad(5), ctx->needs_input_grad(0), {s[10], s[11]});
    variable_list grads(16);
    grads[0] = grad_filters;
    grads[5] = grad_features;
    return grads;
  }
};

at::Tensor cconv_autograd(const at::Tensor& filters, const at::Tensor& out_positions, const at::Tensor& extents,
                          const at::Tensor& offset, const at::Tensor& inp_positions, const at::Tensor& inp_features,
                          const at::Tensor& inp_importance, const at::Tensor& neighbors_index,
                          const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits,
                          bool align_corners, c10::string_view coordinate_mapping, bool normalize,
                          c10::string_view interpolation, const c10::optional<at::Tensor>& corner_cells,
                          const c10::optional<at::Tensor>& corner_weights) {
  if (!at::GradMode::is_enabled() || !(filters.requires_grad() || inp_features.requires_grad())) {
    // No gradient to record: the kernel without building a graph node (about 5 us a call saved).
    at::AutoDispatchBelowADInplaceOrView guard;
    return ops::cconv(filters, out_positions, extents, offset, inp_positions, inp_features, inp_importance,
                      neighbors_index, neighbors_importance, neighbors_row_splits, align_corners,
                      std::string(coordinate_mapping), normalize, std::string(interpolation),
                      {corner_cells.value_or(at::Tensor()), corner_weights.value_or(at::Tensor())});
  }
  return CConvFunction::apply(filters, out_positions, extents, offset, inp_positions, inp_features, inp_importance,
                              neighbors_index, neighbors_importance, neighbors_row_splits, align_corners,
                              std::string(coordinate_mapping), normalize, std::string(interpolation), corner_cells,
                              corner_weights);
}

}  // namespace
}  // namespace dmcf::autograd

TORCH_LIBRARY_IMPL(dmcf, Autograd, m) { m.impl("cconv", dmcf::autograd::cconv_autograd); }
