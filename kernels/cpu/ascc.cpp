// CPU kernels of dmcf::ascc and dmcf::ascc_backward. The pair feature of edge (i, j) is f_i + f_j, so the
// antisymmetric convolution is one pass of the conv engine, not two convolutions.
#include <torch/library.h>

#include "conv_inputs.h"
#include "cpu/conv_common.h"

namespace dmcf::cpu {
namespace {

// The engine's view of the inputs (conv_inputs.h), whose tensors keep its memory alive.
template <typename Index>
EdgeList<Index> edge_list(const AsccInputs& in) {
  return {in.positions.size(0), in.splits.data_ptr<int64_t>(), in.index.data_ptr<Index>(), nullptr};
}

template <typename T, typename Index>
EdgeCorners<T> edge_corners(const AsccInputs& in, const FilterGeometry<T>& g) {
  return compute_corners<T, Index>(g, in.positions.size(0), in.splits.data_ptr<int64_t>(), in.index.data_ptr<Index>(),
                                   in.positions.data_ptr<T>(), in.positions.data_ptr<T>(), make_extents<T>(in.extents),
                                   data_or_null<T>(in.importance), nullptr, false);
}

at::Tensor ascc_cpu(const at::Tensor& filters, const at::Tensor& positions, const at::Tensor& extents,
                    const at::Tensor& features, const at::Tensor& neighbors_index,
                    const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits, bool align_corners,
                    c10::string_view coordinate_mapping, c10::string_view interpolation) {
  const char* op = "dmcf::ascc";
  const ConvSizes s = check_ascc(op, filters, positions, extents, features, neighbors_index, neighbors_importance,
                                 neighbors_row_splits);
  const auto mapping = parse_mapping(op, coordinate_mapping);
  const auto interp = parse_interpolation(op, interpolation);
  const AsccInputs in(filters, positions, extents, features, neighbors_index, neighbors_importance,
                      neighbors_row_splits);
  at::Tensor out = at::empty({s.num_out, s.cout}, filters.options());
  AT_DISPATCH_FLOATING_TYPES(filters.scalar_type(), "dmcf::ascc", [&] {
    using T = scalar_t;
    const auto g = make_geometry<T>(filters, align_corners, mapping, interp, at::Tensor());
    dispatch_index(neighbors_index, [&](auto tag) {
      using Index = decltype(tag);
      const T* f = in.features.data_ptr<T>();
      const EdgeFeatures<T> pair{FeatureMode::Sum, f, f, static_cast<int>(s.cin), s.num_inp};
      apply(edge_list<Index>(in), edge_corners<T, Index>(in, g), pair, g.num_cells(), in.filters.data_ptr<T>(),
            static_cast<int>(s.cout), out.data_ptr<T>(), Write::Set, bf16_products().load());
    });
  });
  return out;
}

std::tuple<at::Tensor, at::Tensor> ascc_backward_cpu(
    const at::Tensor& grad_output, const at::Tensor& filters, const at::Tensor& positions, const at::Tensor& extents,
    const at::Tensor& features, const at::Tensor& neighbors_index, const at::Tensor& neighbors_importance,
    const at::Tensor& neighbors_row_splits, bool align_corners, c10::string_view coordinate_mapping,
    c10::string_view interpolation, bool need_features_grad, bool need_filters_grad) {
  const char* op = "dmcf::ascc_backward";
  const ConvSizes s = check_ascc(op, filters, positions, extents, features, neighbors_index, neighbors_importance,
                                 neighbors_row_splits, grad_output);
  const auto mapping = parse_mapping(op, coordinate_mapping);
  const auto interp = parse_interpolation(op, interpolation);
  const AsccInputs in(filters, positions, extents, features, neighbors_index, neighbors_importance,
                      neighbors_row_splits);
  const at::Tensor grad = grad_output.contiguous();
  at::Tensor grad_features, grad_filters;
  if (need_features_grad) grad_features = at::empty({s.num_inp, s.cin}, filters.options());
  if (need_filters_grad) grad_filters = at::zeros(filters.sizes(), filters.options());
  if (!need_features_grad && !need_filters_grad) return {grad_features, grad_filters};
  AT_DISPATCH_FLOATING_TYPES(filters.scalar_type(), "dmcf::ascc_backward", [&] {
    using T = scalar_t;
    const auto g = make_geometry<T>(filters, align_corners, mapping, interp, at::Tensor());
    dispatch_index(neighbors_index, [&](auto tag) {
      using Index = decltype(tag);
      const auto list = edge_list<Index>(in);
      const auto corners = edge_corners<T, Index>(in, g);
      const int cin = static_cast<int>(s.cin), cout = static_cast<int>(s.cout), cells = g.num_cells();
      if (need_features_grad) {
        // d out_i / d f_i sums the row's own edges; d out_i / d f_j is the transposed pass over inverted lists.
        const at::Tensor wt = transposed_filters(in.filters);
        T* df = grad_features.data_ptr<T>();
        apply(list, corners, EdgeFeatures<T>{FeatureMode::Row, nullptr, grad.data_ptr<T>(), cout, 0}, cells,
              wt.data_ptr<T>(), cin, df, Write::Set);
        const InvertedLists inv = invert(list, s.num_inp);
        apply(inv.view(), corners, EdgeFeatures<T>{FeatureMode::Source, grad.data_ptr<T>(), nullptr, cout, s.num_out}, cells,
              wt.data_ptr<T>(), cin, df, Write::Add);
      }
      if (need_filters_grad) {
        const T* f = in.features.data_ptr<T>();
        filter_gradient(list, corners, EdgeFeatures<T>{FeatureMode::Sum, f, f, cin, s.num_inp}, cells, grad.data_ptr<T>(), cout,
                        grad_filters.data_ptr<T>());
      }
    });
  });
  return {grad_features, grad_filters};
}

}  // namespace
}  // namespace dmcf::cpu

TORCH_LIBRARY_IMPL(dmcf, CPU, m) {
  m.impl("ascc", dmcf::cpu::ascc_cpu);
  m.impl("ascc_backward", dmcf::cpu::ascc_backward_cpu);
}
