// CPU kernels of dmcf::cconv, dmcf::cconv_backward and dmcf::conv_corners: validation, then the conv engine.
#include <torch/library.h>

#include "conv_inputs.h"
#include "cpu/conv_common.h"

namespace dmcf::cpu {
namespace {

constexpr const char* kOp = "dmcf::cconv";

// The engine's view of the inputs (conv_inputs.h), whose tensors keep its memory alive.
template <typename Index>
EdgeList<Index> edge_list(const CConvInputs& in) {
  return {in.out_positions.size(0), in.splits.data_ptr<int64_t>(), in.index.data_ptr<Index>(), nullptr};
}

// The given corners (checked by check_given_corners) or, without them, computed here.
template <typename T, typename Index>
EdgeCorners<T> edge_corners(const CConvInputs& in, const FilterGeometry<T>& g, bool normalize,
                            const c10::optional<at::Tensor>& cells, const c10::optional<at::Tensor>& weights) {
  if (cells)
    return given_corners<T>(g.num_corners(), in.index.size(0), cells->data_ptr<int32_t>(), weights->data_ptr<T>());
  return compute_corners<T, Index>(g, in.out_positions.size(0), in.splits.data_ptr<int64_t>(),
                                   in.index.data_ptr<Index>(), in.out_positions.data_ptr<T>(),
                                   in.inp_positions.data_ptr<T>(), make_extents<T>(in.extents),
                                   data_or_null<T>(in.importance), data_or_null<T>(in.inp_importance), normalize);
}

// Contiguous copies of given corners (or none).
c10::optional<at::Tensor> contiguous(const c10::optional<at::Tensor>& t) {
  return t ? c10::optional<at::Tensor>(t->contiguous()) : c10::nullopt;
}

at::Tensor cconv_cpu(const at::Tensor& filters, const at::Tensor& out_positions, const at::Tensor& extents,
                     const at::Tensor& offset, const at::Tensor& inp_positions, const at::Tensor& inp_features,
                     const at::Tensor& inp_importance, const at::Tensor& neighbors_index,
                     const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits, bool align_corners,
                     c10::string_view coordinate_mapping, bool normalize, c10::string_view interpolation,
                     const c10::optional<at::Tensor>& corner_cells, const c10::optional<at::Tensor>& corner_weights) {
  // With given corners the engine checks the indices and cells as it reads them (Values): a pass over each
  // from memory cost DMCF's 15k step ~4% (41 calls). Without, the corner computation reads positions first.
  const auto check = [&](Values values) {
    const ConvSizes sizes = check_cconv(kOp, filters, out_positions, extents, offset, inp_positions, inp_features,
                                        inp_importance, neighbors_index, neighbors_importance, neighbors_row_splits,
                                        {}, values);
    parse_mapping(kOp, coordinate_mapping);
    check_given_corners(kOp, corner_cells, corner_weights, filters, sizes.num_edges,
                        corners_per_edge(filters.sizes(), parse_interpolation(kOp, interpolation)), values);
    return sizes;
  };
  Values values = corner_cells ? Values::LeftToKernel : Values::Read;
  ConvSizes s = check(values);
  if (values == Values::LeftToKernel && (s.cin == 0 || s.cout == 0)) {  // the engine then reads nothing
    values = Values::Read;
    s = check(values);
  }
  const auto mapping = parse_mapping(kOp, coordinate_mapping);
  const auto interp = parse_interpolation(kOp, interpolation);
  const auto cells = contiguous(corner_cells), weights = contiguous(corner_weights);
  const CConvInputs in(filters, out_positions, extents, inp_positions, inp_features, inp_importance, neighbors_index,
                       neighbors_importance, neighbors_row_splits);
  at::Tensor out = at::empty({s.num_out, s.cout}, filters.options());
  AT_DISPATCH_FLOATING_TYPES(filters.scalar_type(), "dmcf::cconv", [&] {
    using T = scalar_t;
    const auto g = make_geometry<T>(filters, align_corners, mapping, interp, offset);
    dispatch_index(neighbors_index, [&](auto tag) {
      using Index = decltype(tag);
      const auto corners = edge_corners<T, Index>(in, g, normalize, cells, weights);
      const EdgeFeatures<T> f{FeatureMode::Source, in.inp_features.data_ptr<T>(), nullptr, static_cast<int>(s.cin),
                              s.num_inp};
      try {
        apply(edge_list<Index>(in), corners, f, g.num_cells(), in.filters.data_ptr<T>(), static_cast<int>(s.cout),
              out.data_ptr<T>(), Write::Set, bf16_products().load(), values == Values::LeftToKernel);
      } catch (const ValuesOutOfRange& e) {
        check(Values::Read);  // throws, naming the argument
        TORCH_CHECK(false, kOp, ": ", e.what(), " that the argument checks did not find");
      }
    });
  });
  return out;
}

std::tuple<at::Tensor, at::Tensor> cconv_backward_cpu(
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
  const auto cells = contiguous(corner_cells), weights = contiguous(corner_weights);
  const CConvInputs in(filters, out_positions, extents, inp_positions, inp_features, inp_importance, neighbors_index,
                       neighbors_importance, neighbors_row_splits);
  const at::Tensor grad = grad_output.contiguous();
  at::Tensor grad_features, grad_filters;
  if (need_features_grad) grad_features = at::empty({s.num_inp, s.cin}, filters.options());
  if (need_filters_grad) grad_filters = at::zeros(filters.sizes(), filters.options());
  if (!need_features_grad && !need_filters_grad) return {grad_features, grad_filters};
  AT_DISPATCH_FLOATING_TYPES(filters.scalar_type(), "dmcf::cconv_backward", [&] {
    using T = scalar_t;
    const auto g = make_geometry<T>(filters, align_corners, mapping, interp, offset);
    dispatch_index(neighbors_index, [&](auto tag) {
      using Index = decltype(tag);
      const auto list = edge_list<Index>(in);
      const auto corners = edge_corners<T, Index>(in, g, normalize, cells, weights);
      const int cin = static_cast<int>(s.cin), cout = static_cast<int>(s.cout), cells = g.num_cells();
      // Many rows reading few sources (a coarse-to-fine convolution): group the filter gradient by source.
      const bool by_source = need_filters_grad && reads_few_sources(corners, list.rows, s.num_inp, cells);
      InvertedLists inv;
      if (need_features_grad || by_source) inv = invert(list, s.num_inp);
      if (need_features_grad) {
        // The transposed convolution: over the inverted lists, same corners, filters as [cells, Cout, Cin].
        const at::Tensor wt = transposed_filters(in.filters);
        const EdgeFeatures<T> f{FeatureMode::Source, grad.data_ptr<T>(), nullptr, cout, s.num_out};
        apply(inv.view(), corners, f, cells, wt.data_ptr<T>(), cin, grad_features.data_ptr<T>(), Write::Set);
      }
      if (by_source) {
        // The same sum: the im2col of grad_output over the inverted lists times the input features, which
        // gives the filter gradient as [cells, Cout, Cin].
        at::Tensor t = at::zeros({cells, s.cout, s.cin}, filters.options());
        const EdgeFeatures<T> f{FeatureMode::Source, grad.data_ptr<T>(), nullptr, cout, s.num_out};
        filter_gradient(inv.view(), corners, f, cells, in.inp_features.data_ptr<T>(), cin, t.data_ptr<T>());
        grad_filters.copy_(t.transpose(1, 2).reshape(filters.sizes()));
      } else if (need_filters_grad) {
        const EdgeFeatures<T> f{FeatureMode::Source, in.inp_features.data_ptr<T>(), nullptr, cin, s.num_inp};
        filter_gradient(list, corners, f, cells, grad.data_ptr<T>(), cout, grad_filters.data_ptr<T>());
      }
    });
  });
  return {grad_features, grad_filters};
}

std::tuple<at::Tensor, at::Tensor> conv_corners_cpu(c10::ArrayRef<int64_t> kernel_size, const at::Tensor& out_positions,
                                                    const at::Tensor& extents, const at::Tensor& offset,
                                                    const at::Tensor& inp_positions, const at::Tensor& inp_importance,
                                                    const at::Tensor& neighbors_index,
                                                    const at::Tensor& neighbors_importance,
                                                    const at::Tensor& neighbors_row_splits, bool align_corners,
                                                    c10::string_view coordinate_mapping, bool normalize,
                                                    c10::string_view interpolation) {
  const char* op = "dmcf::conv_corners";
  const int64_t num_edges =
      check_conv_corners(op, kernel_size, out_positions, extents, offset, inp_positions, inp_importance,
                         neighbors_index, neighbors_importance, neighbors_row_splits);
  const auto mapping = parse_mapping(op, coordinate_mapping);
  const auto interp = parse_interpolation(op, interpolation);
  const int per_edge = corners_per_edge(kernel_size, interp);
  at::Tensor cells = at::empty({num_edges, per_edge}, out_positions.options().dtype(at::kInt));
  at::Tensor weights = at::empty({num_edges, per_edge}, out_positions.options());
  const at::Tensor unread = at::empty({0}, out_positions.options());  // filters and features
  const CConvInputs in(unread, out_positions, extents, inp_positions, unread, inp_importance, neighbors_index,
                       neighbors_importance, neighbors_row_splits);
  AT_DISPATCH_FLOATING_TYPES(out_positions.scalar_type(), "dmcf::conv_corners", [&] {
    using T = scalar_t;
    const auto g = make_geometry<T>(kernel_size, align_corners, mapping, interp, offset);
    dispatch_index(neighbors_index, [&](auto tag) {
      using Index = decltype(tag);
      compute_corners_into<T, Index>(g, in.out_positions.size(0), in.splits.data_ptr<int64_t>(),
                                     in.index.data_ptr<Index>(), in.out_positions.data_ptr<T>(),
                                     in.inp_positions.data_ptr<T>(), make_extents<T>(in.extents),
                                     data_or_null<T>(in.importance), data_or_null<T>(in.inp_importance), normalize,
                                     cells.data_ptr<int32_t>(), weights.data_ptr<T>());
    });
  });
  return {cells, weights};
}

}  // namespace
}  // namespace dmcf::cpu

TORCH_LIBRARY_IMPL(dmcf, CPU, m) {
  m.impl("cconv", dmcf::cpu::cconv_cpu);
  m.impl("cconv_backward", dmcf::cpu::cconv_backward_cpu);
  m.impl("conv_corners", dmcf::cpu::conv_corners_cpu);
}
