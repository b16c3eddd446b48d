// CUDA kernels of dmcf::cconv and dmcf::cconv_backward (torch-free; registered by cconv_adapter.cpp).
#include "cuda/conv_engine.cuh"

namespace dmcf::cuda {

template <typename T, typename Index>
void cconv_forward(const ConvArgs<T, Index>& a, const T* features, const T* filters, T* out, const Context& ctx) {
  if (a.num_out == 0 || a.num_edges == 0 || a.cin == 0 || a.cout == 0) return;
  using namespace detail;
  const Corners<T> corners = compute_corners(a, a.inp_importance, ctx);
  const Lists<Index> list{a.num_out, a.splits, a.index, nullptr};
  apply(list, corners, Features<T>{FeatureMode::Source, features, nullptr, a.cin}, a.geometry.num_cells(), filters,
        a.cout, out, ctx);
}

template <typename T, typename Index>
void cconv_backward(const ConvArgs<T, Index>& a, const T* features, const T* filters_t, const T* grad_out,
                    T* grad_features, T* grad_filters, const Context& ctx) {
  if (a.num_out == 0 || a.num_edges == 0 || a.cin == 0 || a.cout == 0) return;
  if (!grad_features && !grad_filters) return;
  using namespace detail;
  const Corners<T> corners = compute_corners(a, a.inp_importance, ctx);
  const Lists<Index> list{a.num_out, a.splits, a.index, nullptr};
  const int cells = a.geometry.num_cells();
  if (grad_features) {
    // The transposed convolution: over the inverted lists, same corners, filters as [cells, Cout, Cin].
    const Lists<int64_t> inv = invert(list, corners.row_of_edge, a.num_edges, a.num_inp, ctx);
    apply(inv, corners, Features<T>{FeatureMode::Source, grad_out, nullptr, a.cout}, cells, filters_t, a.cin,
          grad_features, ctx);
  }
  if (grad_filters)
    filter_gradient(list, corners, Features<T>{FeatureMode::Source, features, nullptr, a.cin}, cells, grad_out,
                    a.cout, grad_filters, ctx);
}

#define DMCF_INSTANTIATE(T, Index)                                                                              \
  template void cconv_forward<T, Index>(const ConvArgs<T, Index>&, const T*, const T*, T*, const Context&);     \
  template void cconv_backward<T, Index>(const ConvArgs<T, Index>&, const T*, const T*, const T*, T*, T*,       \
                                         const Context&);
DMCF_INSTANTIATE(float, int32_t)
DMCF_INSTANTIATE(float, int64_t)
DMCF_INSTANTIATE(double, int32_t)
DMCF_INSTANTIATE(double, int64_t)
#undef DMCF_INSTANTIATE

}  // namespace dmcf::cuda
