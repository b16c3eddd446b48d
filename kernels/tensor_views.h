// What the CPU and CUDA adapters of cconv and ascc share: turning validated tensors into the kernels' plain
// inputs (kernel grid, extents, optional pointers, the index type).
#pragma once

#include <ATen/ATen.h>

#include <cstdint>

#include "impl/filter_coordinates.h"

namespace dmcf {

// The kernel grid of kernel_size [D, H, W, ...] (a filters tensor's sizes will do); offset (3 values, any
// device) or undefined for zeros.
template <typename T>
impl::FilterGeometry<T> make_geometry(at::IntArrayRef kernel_size, bool align_corners, impl::Mapping mapping,
                                      impl::Interpolation interpolation, const at::Tensor& offset) {
  const at::Tensor o = offset.defined() ? offset.to(at::kCPU).contiguous() : at::Tensor();
  return impl::filter_geometry<T>(kernel_size[0], kernel_size[1], kernel_size[2], mapping, interpolation,
                                  align_corners, o.defined() ? o.data_ptr<T>() : nullptr);
}

template <typename T>
impl::FilterGeometry<T> make_geometry(const at::Tensor& filters, bool align_corners, impl::Mapping mapping,
                                      impl::Interpolation interpolation, const at::Tensor& offset) {
  return make_geometry<T>(filters.sizes(), align_corners, mapping, interpolation, offset);
}

// Interpolation corners per edge for kernel_size [D, H, W, ...] (impl::FilterGeometry::num_corners).
inline int corners_per_edge(at::IntArrayRef kernel_size, impl::Interpolation interpolation) {
  return impl::filter_geometry<float>(kernel_size[0], kernel_size[1], kernel_size[2], impl::Mapping::Identity,
                                      interpolation, true, nullptr)
      .num_corners();
}

template <typename T>
impl::Extents<T> make_extents(const at::Tensor& contiguous_extents) {
  return {contiguous_extents.data_ptr<T>(), contiguous_extents.size(0) > 1, contiguous_extents.size(1) == 3};
}

template <typename T>
const T* data_or_null(const at::Tensor& t) {
  return t.numel() ? t.data_ptr<T>() : nullptr;
}

// Calls fn(Index{}) with the C++ type of the neighbour index (int32 or int64).
template <typename F>
void dispatch_index(const at::Tensor& index, F&& fn) {
  if (index.scalar_type() == at::kInt)
    fn(int32_t{});
  else
    fn(int64_t{});
}

// Filters [D, H, W, Cin, Cout] as [cells, Cout, Cin]: the layout the transposed (feature-gradient) pass reads.
inline at::Tensor transposed_filters(const at::Tensor& filters) {
  return filters.permute({0, 1, 2, 4, 3}).contiguous();
}

}  // namespace dmcf
