// CPU kernels of dmcf::cconv and dmcf::cconv_backward: validation, then the conv engine.
#include <torch/library.h>

#include "cpu/conv_common.h"

namespace dmcf::cpu {
namespace {

constexpr const char* kOp = "dmcf::cconv";

// Contiguous inputs plus the engine's view of them; the tensors keep the views' memory alive.
struct CConvInputs {
  at::Tensor filters, out_positions, extents, inp_positions, inp_features, inp_importance, index, importance, splits;
  CConvInputs(const at::Tensor& f, const at::Tensor& op, const at::Tensor& ex, const at::Tensor& ip,
              const at::Tensor& feat, const at::Tensor& iimp, const at::Tensor& idx, const at::Tensor& nimp,
              const at::Tensor& sp)
      : filters(f.contiguous()), out_positions(op.contiguous()), extents(ex.contiguous()),
        inp_positions(ip.contiguous()), inp_features(feat.contiguous()), inp_importance(iimp.contiguous()),
        index(idx.contiguous()), importance(nimp.contiguous()), splits(sp.contiguous()) {}

  template <typename Index>
  EdgeList<Index> list() const {
    return {out_positions.size(0), splits.data_ptr<int64_t>(), index.data_ptr<Index>(), nullptr};
  }

  template <typename T, typename Index>
  EdgeCorners<T> corners(const FilterGeometry<T>& g, bool normalize) const {
    return compute_corners<T, Index>(g, out_positions.size(0), splits.data_ptr<int64_t>(), index.data_ptr<Index>(),
                                     out_positions.data_ptr<T>(), inp_positions.data_ptr<T>(), make_extents<T>(extents),
                                     data_or_null<T>(importance), data_or_null<T>(inp_importance), normalize);
  }
};

at::Tensor cconv_cpu(const at::Tensor& filters, const at::Tensor& out_positions, const at::Tensor& extents,
                     const at::Tensor& offset, const at::Tensor& inp_positions, const at::Tensor& inp_features,
                     const at::Tensor& inp_importance, const at::Tensor& neighbors_index,
                     const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits, bool align_corners,
                     c10::string_view coordinate_mapping, bool normalize, c10::string_view interpolation) {
  const ConvSizes s = check_cconv(kOp, filters, out_positions, extents, offset, inp_positions, inp_features,
                                  inp_importance, neighbors_index, neighbors_importance, neighbors_row_splits);
  const auto mapping = parse_mapping(kOp, coordinate_mapping);
  const auto interp = parse_interpolation(kOp, interpolation);
  const CConvInputs in(filters, out_positions, extents, inp_positions, inp_features, inp_importance, neighbors_index,
                       neighbors_importance, neighbors_row_splits);
  at::Tensor out = at::zeros({s.num_out, s.cout}, filters.options());
  AT_DISPATCH_FLOATING_TYPES(filters.scalar_type(), "dmcf::cconv", [&] {
    using T = scalar_t;
    const auto g = make_geometry<T>(filters, align_corners, mapping, interp, offset);
    dispatch_index(neighbors_index, [&](auto tag) {
      using Index = decltype(tag);
      const auto corners = in.corners<T, Index>(g, normalize);
      const EdgeFeatures<T> f{FeatureMode::Source, in.inp_features.data_ptr<T>(), nullptr, static_cast<int>(s.cin),
                              s.num_inp};
      apply(in.list<Index>(), corners, f, g.num_cells(), in.filters.data_ptr<T>(), static_cast<int>(s.cout),
            out.data_ptr<T>());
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
    bool need_filters_grad) {
  const char* op = "dmcf::cconv_backward";
  const ConvSizes s = check_cconv(op, filters, out_positions, extents, offset, inp_positions, inp_features,
                                  inp_importance, neighbors_index, neighbors_importance, neighbors_row_splits,
                                  grad_output);
  const auto mapping = parse_mapping(op, coordinate_mapping);
  const auto interp = parse_interpolation(op, interpolation);
  const CConvInputs in(filters, out_positions, extents, inp_positions, inp_features, inp_importance, neighbors_index,
                       neighbors_importance, neighbors_row_splits);
  const at::Tensor grad = grad_output.contiguous();
  at::Tensor grad_features, grad_filters;
  if (need_features_grad) grad_features = at::zeros({s.num_inp, s.cin}, filters.options());
  if (need_filters_grad) grad_filters = at::zeros(filters.sizes(), filters.options());
  if (!need_features_grad && !need_filters_grad) return {grad_features, grad_filters};
  AT_DISPATCH_FLOATING_TYPES(filters.scalar_type(), "dmcf::cconv_backward", [&] {
    using T = scalar_t;
    const auto g = make_geometry<T>(filters, align_corners, mapping, interp, offset);
    dispatch_index(neighbors_index, [&](auto tag) {
      using Index = decltype(tag);
      const auto list = in.list<Index>();
      const auto corners = in.corners<T, Index>(g, normalize);
      const int cin = static_cast<int>(s.cin), cout = static_cast<int>(s.cout), cells = g.num_cells();
      // Many rows reading few sources (a coarse-to-fine convolution): group the filter gradient by source.
      const bool by_source = need_filters_grad && reads_few_sources(corners, list.rows, s.num_inp, cells);
      InvertedLists inv;
      if (need_features_grad || by_source) inv = invert(list, s.num_inp);
      if (need_features_grad) {
        // The transposed convolution: over the inverted lists, same corners, filters as [cells, Cout, Cin].
        const at::Tensor wt = transposed_filters(in.filters);
        const EdgeFeatures<T> f{FeatureMode::Source, grad.data_ptr<T>(), nullptr, cout, s.num_out};
        apply(inv.view(), corners, f, cells, wt.data_ptr<T>(), cin, grad_features.data_ptr<T>());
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

}  // namespace
}  // namespace dmcf::cpu

TORCH_LIBRARY_IMPL(dmcf, CPU, m) {
  m.impl("cconv", dmcf::cpu::cconv_cpu);
  m.impl("cconv_backward", dmcf::cpu::cconv_backward_cpu);
}
