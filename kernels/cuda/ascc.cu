// CUDA kernels of dmcf::ascc and dmcf::ascc_backward (torch-free; registered by ascc_adapter.cpp). The pair
// feature of edge (i, j) is f_i + f_j, so the antisymmetric convolution is one pass of the engine.
#include "cuda/conv_engine.cuh"

namespace dmcf::cuda {

template <typename T, typename Index>
void ascc_forward(const ConvArgs<T, Index>& a, const T* features, const T* filters, T* out, const Context& ctx) {
  if (a.num_out == 0 || a.num_edges == 0 || a.cin == 0 || a.cout == 0) return;
  using namespace detail;
  const Corners<T> corners = compute_corners(a, static_cast<const T*>(nullptr), ctx);
  const Lists<Index> list{a.num_out, a.splits, a.index, nullptr};
  apply(list, corners, Features<T>{FeatureMode::Sum, features, features, a.cin}, a.geometry.num_cells(), filters,
        a.cout, out, ctx);
}

template <typename T, typename Index>
void ascc_backward(const ConvArgs<T, Index>& a, const T* features, const T* filters_t, const T* grad_out,
                   T* grad_features, T* grad_filters, const Context& ctx) {
  if (a.num_out == 0 || a.num_edges == 0 || a.cin == 0 || a.cout == 0) return;
  if (!grad_features && !grad_filters) return;
  using namespace detail;
  const Corners<T> corners = compute_corners(a, static_cast<const T*>(nullptr), ctx);
  const Lists<Index> list{a.num_out, a.splits, a.index, nullptr};
  const int cells = a.geometry.num_cells();
  if (grad_features) {
    // d out_i / d f_i sums the row's own edges; d out_i / d f_j is the transposed pass over inverted lists.
    apply(list, corners, Features<T>{FeatureMode::Row, nullptr, grad_out, a.cout}, cells, filters_t, a.cin,
          grad_features, ctx);
    const Lists<int64_t> inv = invert(list, corners.row_of_edge, a.num_edges, a.num_inp, ctx);
    apply(inv, corners, Features<T>{FeatureMode::Source, grad_out, nullptr, a.cout}, cells, filters_t, a.cin,
          grad_features, ctx);
  }
  if (grad_filters)
    filter_gradient(list, corners, Features<T>{FeatureMode::Sum, features, features, a.cin}, cells, grad_out, a.cout,
                    grad_filters, ctx);
}

#define DMCF_INSTANTIATE(T, Index)                                                                             \
  template void ascc_forward<T, Index>(const ConvArgs<T, Index>&, const T*, const T*, T*, const Context&);     \
  template void ascc_backward<T, Index>(const ConvArgs<T, Index>&, const T*, const T*, const T*, T*, T*,       \
                                        const Context&);
DMCF_INSTANTIATE(float, int32_t)
DMCF_INSTANTIATE(float, int64_t)
DMCF_INSTANTIATE(double, int32_t)
DMCF_INSTANTIATE(double, int64_t)
#undef DMCF_INSTANTIATE

}  // namespace dmcf::cuda
