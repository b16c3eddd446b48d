// The CUDA kernels of the dmcf operators as plain functions: raw device pointers, sizes and a stream, no torch
// types, so kernels/cuda/*.cu compile with nvcc alone. The torch-facing adapters (kernels/cuda/*_adapter.cpp)
// validate the tensors with kernels/checks.h, call these and register them for the CUDA dispatch key.
//
// File stems follow kernels/cpu: cconv.cu (+ cconv_adapter.cpp), ascc.cu, radius_search.cu, query_points.cu;
// conv_engine.cuh holds what cconv.cu and ascc.cu share. Every failure (a launch, a CUDA or cuBLAS call) throws
// std::runtime_error naming the kernel or call; the adapters turn it into a c10::Error naming the operator.
#pragma once

#include <cuda_runtime_api.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <utility>

#include "impl/filter_coordinates.h"

namespace dmcf::cuda {

// Device scratch memory for one operator call, from the caller's allocator (the adapters: torch's caching
// allocator, ordered on the call's stream). Memory stays valid until the call returns.
class Scratch {
 public:
  virtual ~Scratch() = default;
  virtual void* allocate(size_t bytes) = 0;
  template <typename T>
  T* get(int64_t count) {
    return static_cast<T*>(allocate(static_cast<size_t>(count > 0 ? count : 1) * sizeof(T)));
  }
};

struct Context {
  cudaStream_t stream;
  Scratch* scratch;
};

// A convolution's rows (output points) and their CSR edges into the sources (input points); every pointer is
// device memory. ascc passes the same points as rows and sources and no source importance.
template <typename T, typename Index>
struct ConvArgs {
  impl::FilterGeometry<T> geometry;
  int64_t num_out = 0, num_inp = 0, num_edges = 0;
  int cin = 0, cout = 0;
  const int64_t* splits = nullptr;     // [num_out + 1]
  const Index* index = nullptr;        // [num_edges]
  const T* out_positions = nullptr;    // [num_out, 3]
  const T* inp_positions = nullptr;    // [num_inp, 3]
  impl::Extents<T> extents{};          // device data
  const T* edge_importance = nullptr;  // [num_edges] or null (ones)
  const T* inp_importance = nullptr;   // [num_inp] or null (ones)
  bool normalize = false;
};

// dmcf::cconv. features [num_inp, cin]; filters [cells, cin, cout]; out [num_out, cout], zero on entry.
template <typename T, typename Index>
void cconv_forward(const ConvArgs<T, Index>& a, const T* features, const T* filters, T* out, const Context& ctx);

// dmcf::cconv_backward. filters_t: the filters as [cells, cout, cin]; grad_out [num_out, cout]. grad_features
// [num_inp, cin] and grad_filters [cells, cin, cout] are zero on entry; either may be null (not wanted).
template <typename T, typename Index>
void cconv_backward(const ConvArgs<T, Index>& a, const T* features, const T* filters_t, const T* grad_out,
                    T* grad_features, T* grad_filters, const Context& ctx);

// dmcf::ascc and its backward (a.num_inp == a.num_out, a.inp_positions == a.out_positions): the pair feature of
// edge (i, j) is f_i + f_j. Same layouts as cconv.
template <typename T, typename Index>
void ascc_forward(const ConvArgs<T, Index>& a, const T* features, const T* filters, T* out, const Context& ctx);
template <typename T, typename Index>
void ascc_backward(const ConvArgs<T, Index>& a, const T* features, const T* filters_t, const T* grad_out,
                   T* grad_features, T* grad_filters, const Context& ctx);

// dmcf::radius_search on a uniform grid (the CPU's rows: inclusive L2 radius, squared distances, rows sorted by
// index). splits [m + 1] (device) is written; alloc(E) returns the device outputs (int32 index [E], squared
// distances [E] or null). One host synchronisation: the number of pairs.
template <typename T>
void radius_search(const T* points, int64_t n, const T* queries, int64_t m, T radius, bool ignore_query_point,
                   int64_t* splits,
                   const std::function<std::pair<int32_t*, T*>(int64_t)>& alloc, const Context& ctx);

// dmcf::query_points (the CPU's lattice and order). voxel[a] = voxel_size[a] * stride (0: axis not gridded);
// alloc(count) returns the device output [count, 3].
template <typename T>
void query_points(const T* points, int64_t n, const double voxel[3], const std::function<T*(int64_t)>& alloc,
                  const Context& ctx);

}  // namespace dmcf::cuda
