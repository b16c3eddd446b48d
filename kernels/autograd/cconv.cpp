// Autograd of dmcf::cconv and dmcf::cconv_backward: gradients for inp_features and filters to any order (none
// for positions, extents, offset or the importances, as in the reference); see bilinear.h.
#include <torch/library.h>

#include "autograd/bilinear.h"

namespace dmcf::autograd {
namespace {

// Everything of a cconv call but the filters, the features and the output gradient.
struct CConvCall {
  static constexpr const char* kName = "dmcf::cconv";
  at::Tensor out_positions, extents, offset, inp_positions, inp_importance, neighbors_index, neighbors_importance,
      neighbors_row_splits;
  bool align_corners;
  std::string coordinate_mapping;
  bool normalize;
  std::string interpolation;
  ops::Corners corners;  // undefined: cconv computes them

  at::Tensor apply(const at::Tensor& filters, const at::Tensor& features) const {
    return ops::cconv(filters, out_positions, extents, offset, inp_positions, features, inp_importance,
                      neighbors_index, neighbors_importance, neighbors_row_splits, align_corners, coordinate_mapping,
                      normalize, interpolation, corners);
  }

  std::tuple<at::Tensor, at::Tensor> gradients(const at::Tensor& g, const at::Tensor& filters,
                                               const at::Tensor& features, bool need_features,
                                               bool need_filters) const {
    return ops::cconv_backward(g, filters, out_positions, extents, offset, inp_positions, features, inp_importance,
                               neighbors_index, neighbors_importance, neighbors_row_splits, align_corners,
                               coordinate_mapping, normalize, interpolation, need_features, need_filters, corners);
  }

  std::vector<at::Tensor> tensors() const {
    return {out_positions,        extents,       offset,        inp_positions, inp_importance, neighbors_index,
            neighbors_importance, neighbors_row_splits, corners.cells, corners.weights};
  }

  void save_settings(AutogradContext* ctx) const {
    ctx->saved_data["align_corners"] = align_corners;
    ctx->saved_data["coordinate_mapping"] = coordinate_mapping;
    ctx->saved_data["normalize"] = normalize;
    ctx->saved_data["interpolation"] = interpolation;
  }

  static CConvCall load(AutogradContext* ctx, const variable_list& s, size_t i) {
    return {s[i],
            s[i + 1],
            s[i + 2],
            s[i + 3],
            s[i + 4],
            s[i + 5],
            s[i + 6],
            s[i + 7],
            ctx->saved_data["align_corners"].toBool(),
            ctx->saved_data["coordinate_mapping"].toStringRef(),
            ctx->saved_data["normalize"].toBool(),
            ctx->saved_data["interpolation"].toStringRef(),
            {s[i + 8], s[i + 9]}};
  }
};

CConvCall make_call(const at::Tensor& out_positions, const at::Tensor& extents, const at::Tensor& offset,
                    const at::Tensor& inp_positions, const at::Tensor& inp_importance,
                    const at::Tensor& neighbors_index, const at::Tensor& neighbors_importance,
                    const at::Tensor& neighbors_row_splits, bool align_corners, c10::string_view coordinate_mapping,
                    bool normalize, c10::string_view interpolation, const c10::optional<at::Tensor>& corner_cells,
                    const c10::optional<at::Tensor>& corner_weights) {
  return {out_positions,
          extents,
          offset,
          inp_positions,
          inp_importance,
          neighbors_index,
          neighbors_importance,
          neighbors_row_splits,
          align_corners,
          std::string(coordinate_mapping),
          normalize,
          std::string(interpolation),
          {corner_cells.value_or(at::Tensor()), corner_weights.value_or(at::Tensor())}};
}

at::Tensor cconv_autograd(const at::Tensor& filters, const at::Tensor& out_positions, const at::Tensor& extents,
                          const at::Tensor& offset, const at::Tensor& inp_positions, const at::Tensor& inp_features,
                          const at::Tensor& inp_importance, const at::Tensor& neighbors_index,
                          const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits,
                          bool align_corners, c10::string_view coordinate_mapping, bool normalize,
                          c10::string_view interpolation, const c10::optional<at::Tensor>& corner_cells,
                          const c10::optional<at::Tensor>& corner_weights) {
  return operator_autograd(make_call(out_positions, extents, offset, inp_positions, inp_importance, neighbors_index,
                                     neighbors_importance, neighbors_row_splits, align_corners, coordinate_mapping,
                                     normalize, interpolation, corner_cells, corner_weights),
                           filters, inp_features);
}

std::tuple<at::Tensor, at::Tensor> cconv_backward_autograd(
    const at::Tensor& grad_output, const at::Tensor& filters, const at::Tensor& out_positions,
    const at::Tensor& extents, const at::Tensor& offset, const at::Tensor& inp_positions,
    const at::Tensor& inp_features, const at::Tensor& inp_importance, const at::Tensor& neighbors_index,
    const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits, bool align_corners,
    c10::string_view coordinate_mapping, bool normalize, c10::string_view interpolation, bool need_features_grad,
    bool need_filters_grad, const c10::optional<at::Tensor>& corner_cells,
    const c10::optional<at::Tensor>& corner_weights) {
  return gradients_autograd(make_call(out_positions, extents, offset, inp_positions, inp_importance, neighbors_index,
                                      neighbors_importance, neighbors_row_splits, align_corners, coordinate_mapping,
                                      normalize, interpolation, corner_cells, corner_weights),
                            grad_output, filters, inp_features, need_features_grad, need_filters_grad);
}

}  // namespace
}  // namespace dmcf::autograd

TORCH_LIBRARY_IMPL(dmcf, Autograd, m) {
  m.impl("cconv", dmcf::autograd::cconv_autograd);
  m.impl("cconv_backward", dmcf::autograd::cconv_backward_autograd);
}
