// CUDA registration of dmcf::ascc and dmcf::ascc_backward: validation (checks.h), contiguous tensors, then the
// torch-free launches of ascc.cu.
#include <torch/library.h>

#include "checks.h"
#include "conv_inputs.h"
#include "cuda/adapter_common.h"

namespace dmcf::cuda {
namespace {

// The launch arguments of the inputs (conv_inputs.h), whose tensors keep their memory alive.
template <typename T, typename Index>
ConvArgs<T, Index> launch_args(const AsccInputs& in, const ConvSizes& s, const impl::FilterGeometry<T>& g) {
  ConvArgs<T, Index> a;
  a.geometry = g;
  a.num_out = a.num_inp = s.num_out;
  a.num_edges = s.num_edges;
  a.cin = static_cast<int>(s.cin);
  a.cout = static_cast<int>(s.cout);
  a.splits = in.splits.data_ptr<int64_t>();
  a.index = in.index.data_ptr<Index>();
  a.out_positions = a.inp_positions = in.positions.data_ptr<T>();
  a.extents = make_extents<T>(in.extents);
  a.edge_importance = data_or_null<T>(in.importance);
  return a;
}

at::Tensor ascc_cuda(const at::Tensor& filters, const at::Tensor& positions, const at::Tensor& extents,
                     const at::Tensor& features, const at::Tensor& neighbors_index,
                     const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits,
                     bool align_corners, c10::string_view coordinate_mapping, c10::string_view interpolation) {
  const char* op = "dmcf::ascc";
  const ConvSizes s = check_ascc(op, filters, positions, extents, features, neighbors_index, neighbors_importance,
                                 neighbors_row_splits);
  const auto mapping = parse_mapping(op, coordinate_mapping);
  const auto interp = parse_interpolation(op, interpolation);
  const AsccInputs in(filters, positions, extents, features, neighbors_index, neighbors_importance,
                      neighbors_row_splits);
  at::Tensor out = at::zeros({s.num_out, s.cout}, filters.options());
  AT_DISPATCH_FLOATING_TYPES(filters.scalar_type(), "dmcf::ascc (CUDA)", [&] {
    using T = scalar_t;
    const auto g = make_geometry<T>(filters, align_corners, mapping, interp, at::Tensor());
    dispatch_index(neighbors_index, [&](auto tag) {
      using Index = decltype(tag);
      run_on_device(op, filters, [&](const Context& ctx) {
        ascc_forward<T, Index>(launch_args<T, Index>(in, s, g), in.features.data_ptr<T>(), in.filters.data_ptr<T>(),
                               out.data_ptr<T>(), ctx);
      });
    });
  });
  return out;
}

std::tuple<at::Tensor, at::Tensor> ascc_backward_cuda(
    const at::Tensor& grad_output, const at::Tensor& filters, const at::Tensor& positions, const at::Tensor& extents,
    const at::Tensor& features, const at::Tensor& neighbors_index, const at::Tensor& neighbors_importance,
    const at::Tensor& neighbors_row_splits, bool align_corners, c10::string_view coordinate_mapping,
    c10::string_view interpolation, bool need_features_grad, bool need_filters_grad) {
  const char* op = "dmcf::ascc_backward";
  const ConvSizes s = check_ascc(op, filters, positions, extents, features, neighbors_index, neighbors_importance,
                                 neighbors_row_splits, grad_output);
  const auto mapping = parse_mapping(op, coordinate_mapping);
  const auto interp = parse_interpolation(op, interpolation);
  at::Tensor grad_features, grad_filters;
  if (need_features_grad) grad_features = at::zeros({s.num_inp, s.cin}, filters.options());
  if (need_filters_grad) grad_filters = at::zeros(filters.sizes(), filters.options());
  if (!need_features_grad && !need_filters_grad) return {grad_features, grad_filters};
  const AsccInputs in(filters, positions, extents, features, neighbors_index, neighbors_importance,
                      neighbors_row_splits);
  const at::Tensor grad = grad_output.contiguous();
  const at::Tensor wt = need_features_grad ? transposed_filters(in.filters) : at::Tensor();
  AT_DISPATCH_FLOATING_TYPES(filters.scalar_type(), "dmcf::ascc_backward (CUDA)", [&] {
    using T = scalar_t;
    const auto g = make_geometry<T>(filters, align_corners, mapping, interp, at::Tensor());
    dispatch_index(neighbors_index, [&](auto tag) {
      using Index = decltype(tag);
      run_on_device(op, filters, [&](const Context& ctx) {
        ascc_backward<T, Index>(launch_args<T, Index>(in, s, g), in.features.data_ptr<T>(),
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
  m.impl("ascc", dmcf::cuda::ascc_cuda);
  m.impl("ascc_backward", dmcf::cuda::ascc_backward_cuda);
}
