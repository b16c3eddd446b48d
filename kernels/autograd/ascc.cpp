// Autograd of dmcf::ascc and dmcf::ascc_backward: gradients for features and filters to any order (see
// bilinear.h); none for positions, extents or the importances.
#include <torch/library.h>

#include "autograd/bilinear.h"

namespace dmcf::autograd {
namespace {

// Everything of an ascc call but the filters, the features and the output gradient.
struct AsccCall {
  static constexpr const char* kName = "dmcf::ascc";
  at::Tensor positions, extents, neighbors_index, neighbors_importance, neighbors_row_splits;
  bool align_corners;
  std::string coordinate_mapping, interpolation;

  at::Tensor apply(const at::Tensor& filters, const at::Tensor& features) const {
    return ops::ascc(filters, positions, extents, features, neighbors_index, neighbors_importance,
                     neighbors_row_splits, align_corners, coordinate_mapping, interpolation);
  }

  std::tuple<at::Tensor, at::Tensor> gradients(const at::Tensor& g, const at::Tensor& filters,
                                               const at::Tensor& features, bool need_features,
                                               bool need_filters) const {
    return ops::ascc_backward(g, filters, positions, extents, features, neighbors_index, neighbors_importance,
                              neighbors_row_splits, align_corners, coordinate_mapping, interpolation, need_features,
                              need_filters);
  }

  std::vector<at::Tensor> tensors() const {
    return {positions, extents, neighbors_index, neighbors_importance, neighbors_row_splits};
  }

  void save_settings(AutogradContext* ctx) const {
    ctx->saved_data["align_corners"] = align_corners;
    ctx->saved_data["coordinate_mapping"] = coordinate_mapping;
    ctx->saved_data["interpolation"] = interpolation;
  }

  static AsccCall load(AutogradContext* ctx, const variable_list& s, size_t i) {
    return {s[i],
            s[i + 1],
            s[i + 2],
            s[i + 3],
            s[i + 4],
            ctx->saved_data["align_corners"].toBool(),
            ctx->saved_data["coordinate_mapping"].toStringRef(),
            ctx->saved_data["interpolation"].toStringRef()};
  }
};

at::Tensor ascc_autograd(const at::Tensor& filters, const at::Tensor& positions, const at::Tensor& extents,
                         const at::Tensor& features, const at::Tensor& neighbors_index,
                         const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits,
                         bool align_corners, c10::string_view coordinate_mapping, c10::string_view interpolation) {
  const AsccCall call{positions,     extents, neighbors_index, neighbors_importance, neighbors_row_splits,
                      align_corners, std::string(coordinate_mapping), std::string(interpolation)};
  return operator_autograd(call, filters, features);
}

std::tuple<at::Tensor, at::Tensor> ascc_backward_autograd(
    const at::Tensor& grad_output, const at::Tensor& filters, const at::Tensor& positions, const at::Tensor& extents,
    const at::Tensor& features, const at::Tensor& neighbors_index, const at::Tensor& neighbors_importance,
    const at::Tensor& neighbors_row_splits, bool align_corners, c10::string_view coordinate_mapping,
    c10::string_view interpolation, bool need_features_grad, bool need_filters_grad) {
  const AsccCall call{positions,     extents, neighbors_index, neighbors_importance, neighbors_row_splits,
                      align_corners, std::string(coordinate_mapping), std::string(interpolation)};
  return gradients_autograd(call, grad_output, filters, features, need_features_grad, need_filters_grad);
}

}  // namespace
}  // namespace dmcf::autograd

TORCH_LIBRARY_IMPL(dmcf, Autograd, m) {
  m.impl("ascc", dmcf::autograd::ascc_autograd);
  m.impl("ascc_backward", dmcf::autograd::ascc_backward_autograd);
}
