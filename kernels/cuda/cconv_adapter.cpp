// CUDA registration of dmcf::cconv and dmcf::cconv_backward: validation (checks.h), contiguous tensors, then
// the torch-free launches of cconv.cu.
#include <torch/library.h>

#include "checks.h"
#include "conv_inputs.h"
#include "cuda/adapter_common.h"

namespace dmcf::cuda {
namespace {

// The launch arguments of the inputs (conv_inputs.h), whose tensors keep their memory alive.
template <typename T, typename Index>
ConvArgs<T, Index> launch_args(const CConvInputs& in, const ConvSizes& s, const impl::FilterGeometry<T>& g,
                               bool normalize) {
  ConvArgs<T, Index> a;
  a.geometry = g;
  a.num_out = s.num_out;
  a.num_inp = s.num_inp;
  a.num_edges = s.num_edges;
  a.cin = static_cast<int>(s.cin);
  a.cout = static_cast<int>(s.cout);
  a.splits = in.splits.data_ptr<int64_t>();
  a.index = in.index.data_ptr<Index>();
  a.out_positions = in.out_positions.data_ptr<T>();
  a.inp_positions = in.inp_positions.data_ptr<T>();
  a.extents = make_extents<T>(in.extents);
  a.edge_importance = data_or_null<T>(in.importance);
  a.inp_importance = data_or_null<T>(in.inp_importance);
  a.normalize = normalize;
  return a;
}

at::Tensor cconv_cuda(const at::Tensor& filters, const at::Tensor& out_positions, const at::Tensor& extents,
                      const at::Tensor& offset, const at::Tensor& inp_positions, const at::Tensor& inp_features,
                      const at::Tensor& inp_importance, const at::Tensor& neighbors_index,
                      const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits,
                      bool align_corners, c10::string_view coordinate_mapping, bool normalize,
                      c10::string_view interpolation, const c10::optional<at::Tensor>& corner_cells,
                      const c10::optional<at::Tensor>& corner_weights) {
  const char* op = "dmcf::cconv";
  const ConvSizes s = check_cconv(op, filters, out_positions, extents, offset, inp_positions, inp_features,
                                  inp_importance, neighbors_index, neighbors_importance, neighbors_row_splits);
  const auto mapping = parse_mapping(op, coordinate_mapping);
  const auto interp = parse_interpolation(op, interpolation);
  // Checked, not read: the device engine computes the corners chunk by chunk as it goes.
  check_given_corners(op, corner_cells, corner_weights, filters, s.num_edges, corners_per_edge(filters.sizes(), interp));
  const CConvInputs in(filters, out_positions, extents, inp_positions, inp_features, inp_importance, neighbors_index,
                       neighbors_importance, neighbors_row_splits);
  at::Tensor out = at::zeros({s.num_out, s.cout}, filters.options());
  AT_DISPATCH_FLOATING_TYPES(filters.scalar_type(), "dmcf::cconv (CUDA)", [&] {
    using T = scalar_t;
    const auto g = make_geometry<T>(filters, align_corners, mapping, interp, offset);
    dispatch_index(neighbors_index, [&](auto tag) {
      using Index = decltype(tag);
      run_on_device(op, filters, [&](const Context& ctx) {
        cconv_forward<T, Index>(launch_args<T, Index>(in, s, g, normalize), in.inp_features.data_ptr<T>(),
                                in.filters.data_ptr<T>(), out.data_ptr<T>(), ctx);
      });
    });
  });
  return out;
}

std::tuple<at::Tensor, at::Tensor> cconv_backward_cuda(
    const at::Tensor& grad_output, const at::Tensor& filters, const at::Tensor& out_positions,
    const at::Tensor& extents, const at::Tensor& offset, const at::Tensor& inp_positions,
    const at::Tensor& inp_features, const at::Tensor& inp_importance, const at::Tensor& neighbors_index,
    const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits, bool align_corners,
    c10::string_view coordinate_mapping, bool normalize, c10::string_view interpolation, bool need_features_grad,
    bool need_filters_grad, const c10::optional<at::Tensor>& corner_cells,
    const c10::optional<at::Tensor>& corner_weights) {
  const char* op = "dmcf::cconv_backward";
  const ConvSizes s = check_cconv(op, filters, out_positions, extents, offset, inp_positions, inp_features,
                                  inp_importance, neighbors_index, neighbors_importance, neighbors_row_splits,
                                  grad_output);
  const auto mapping = parse_mapping(op, coordinate_mapping);
  const auto interp = parse_interpolation(op, interpolation);
  check_given_corners(op, corner_cells, corner_weights, filters, s.num_edges, corners_per_edge(filters.sizes(), interp));
  at::Tensor grad_features, grad_filters;
  if (need_features_grad) grad_features = at::zeros({s.num_inp, s.cin}, filters.options());
  if (need_filters_grad) grad_filters = at::zeros(filters.sizes(), filters.options());
  if (!need_features_grad && !need_filters_grad) return {grad_features, grad_filters};
  const CConvInputs in(filters, out_positions, extents, inp_positions, inp_features, inp_importance, neighbors_index,
                       neighbors_importance, neighbors_row_splits);
  const at::Tensor grad = grad_output.contiguous();
  const at::Tensor wt = need_features_grad ? transposed_filters(in.filters) : at::Tensor();
  AT_DISPATCH_FLOATING_TYPES(filters.scalar_type(), "dmcf::cconv_backward (CUDA)", [&] {
    using T = scalar_t;
    const auto g = make_geometry<T>(filters, align_corners, mapping, interp, offset);
    dispatch_index(neighbors_index, [&](auto tag) {
      using Index = decltype(tag);
      run_on_device(op, filters, [&](const Context& ctx) {
        cconv_backward<T, Index>(launch_args<T, Index>(in, s, g, normalize), in.inp_features.data_ptr<T>(),
                                 wt.defined() ? wt.data_ptr<T>() : nullptr, grad.data_ptr<T>(),
                                 grad_features.defined() ? grad_features.data_ptr<T>() : nullptr,
                                 grad_filters.defined() ? grad_filters.data_ptr<T>() : nullptr, ctx);
      });
    });
  });
  return {grad_features, grad_filters};
}

}  // namespace
}  // namespace dmcf::cuda

TORCH_LIBRARY_IMPL(dmcf, CUDA, m) {
  m.impl("cconv", dmcf::cuda::cconv_cuda);
  m.impl("cconv_backward", dmcf::cuda::cconv_backward_cuda);
}
