// The CUDA engine behind cconv, ascc and their gradients (the GPU counterpart of kernels/cpu/conv_engine.h).
//
// Every pass is "rows x edges x corners", as on the CPU:
//  1. corners: one thread per edge maps the relative position (impl/filter_coordinates.h, the CPU's math) and
//     stores the (cell, weight) pairs of its interpolation corners with every scale folded into the weight;
//  2. im2col: per chunk of rows, one warp per row sums its edges' weighted features into the dense matrix
//     [rows, cells * C] (a warp owns its row: no atomics, a fixed summation order), in shared memory when the
//     row fits, then stored once;
//  3. one cuBLAS GEMM per chunk: out += im2col x filters [cells * C, Cout] for the forward and the feature
//     gradient, grad_filters += im2col^T x grad_out for the filter gradient. The filter gradient is thus a
//     reduction inside the GEMM, with no global atomics, deterministic run to run.
// The feature gradient is the forward over the inverted neighbour lists with transposed filters; the inversion
// is a stable radix sort of the edges by source, so rows stay ascending within a source (deterministic).
#pragma once

#include <cublas_v2.h>
#include <cuda_runtime.h>

#include <cub/device/device_radix_sort.cuh>

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "cuda/device_util.cuh"
#include "cuda/launch.h"
#include "impl/filter_coordinates.h"

namespace dmcf::cuda::detail {

inline void check_blas(cublasStatus_t status, const char* what) {
  if (status != CUBLAS_STATUS_SUCCESS)
    throw std::runtime_error(std::string("dmcf CUDA: ") + what + ": cuBLAS status " + std::to_string(int(status)));
}

// One cuBLAS handle per device and host thread, created on first use and kept (as torch keeps its own), set to
// the call's stream. Default math: no TF32, so float32 results stay comparable with the CPU's.
inline cublasHandle_t blas_handle(cudaStream_t stream) {
  int device = 0;
  check(cudaGetDevice(&device), "cudaGetDevice");
  thread_local std::vector<cublasHandle_t> handles;
  if (handles.size() <= static_cast<size_t>(device)) handles.resize(device + 1, nullptr);
  if (!handles[device]) check_blas(cublasCreate(&handles[device]), "cublasCreate");
  check_blas(cublasSetStream(handles[device], stream), "cublasSetStream");
  return handles[device];
}

inline cublasStatus_t gemm(cublasHandle_t h, cublasOperation_t ta, cublasOperation_t tb, int m, int n, int k,
                           const float* alpha, const float* a, int lda, const float* b, int ldb, const float* beta,
                           float* c, int ldc) {
  return cublasSgemm(h, ta, tb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
}
inline cublasStatus_t gemm(cublasHandle_t h, cublasOperation_t ta, cublasOperation_t tb, int m, int n, int k,
                           const double* alpha, const double* a, int lda, const double* b, int ldb,
                           const double* beta, double* c, int ldc) {
  return cublasDgemm(h, ta, tb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
}

// Interpolation corners of every edge: cell [E * per], weight [E * per] (all scales folded in), and the row of
// each edge (the inversion needs it).
template <typename T>
struct Corners {
  int per = 0;
  const int32_t* cell = nullptr;
  const T* weight = nullptr;
  const int64_t* row_of_edge = nullptr;
};

// CSR rows over edges; edge_id maps an edge of this list to its corners (null: the same position).
template <typename Index>
struct Lists {
  int64_t rows;
  const int64_t* splits;
  const Index* src;
  const int64_t* edge_id;
};

// Which vector edge (r, j) contributes: the source's feature, the row's own, or their sum (ASCC).
enum class FeatureMode { Source, Row, Sum };

template <typename T>
struct Features {
  FeatureMode mode;
  const T* src;  // [sources, channels]
  const T* row;  // [rows, channels]
  int channels;
};

// 1 / (sum of the edge importances of the row), or 1 when that sum is 0 (cconv.md 1.4).
template <typename T>
__global__ void row_scale_kernel(int64_t rows, const int64_t* splits, const T* edge_importance, T* scale) {
  const int64_t r = int64_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (r >= rows) return;
  T n = T(0);
  for (int64_t e = splits[r]; e < splits[r + 1]; ++e) n += edge_importance ? edge_importance[e] : T(1);
  scale[r] = n != T(0) ? T(1) / n : T(1);
}

template <impl::Mapping M, typename T, typename Index>
__global__ void corners_kernel(impl::FilterGeometry<T> g, int64_t rows, int64_t num_edges, const int64_t* splits,
                               const Index* src, const T* row_pos, const T* src_pos, impl::Extents<T> extents,
                               const T* edge_importance, const T* src_importance, const T* row_scale, int per,
                               int32_t* cell, T* weight, int64_t* row_of_edge) {
  const int64_t e = int64_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (e >= num_edges) return;
  const int64_t r = row_of(splits, rows, e);
  const int64_t j = src[e];
  T u[3] = {src_pos[3 * j] - row_pos[3 * r], src_pos[3 * j + 1] - row_pos[3 * r + 1],
            src_pos[3 * j + 2] - row_pos[3 * r + 2]};
  T ext[3];
  extents.of_row(r, ext);
  impl::map_to_unit_cube<M>(u[0], u[1], u[2], ext[0], ext[1], ext[2]);
  T s = row_scale ? row_scale[r] : T(1);
  if (edge_importance) s *= edge_importance[e];
  if (src_importance) s *= src_importance[j];
  int c[impl::kMaxCorners];
  T w[impl::kMaxCorners];
  impl::unit_cube_corners(g, u, c, w);
  for (int k = 0; k < per; ++k) {
    cell[e * per + k] = c[k];
    weight[e * per + k] = w[k] * s;
  }
  row_of_edge[e] = r;
}

// Corners of the edges of rows at row_pos reading sources at src_pos (the CPU's compute_corners).
template <typename T, typename Index>
Corners<T> compute_corners(const ConvArgs<T, Index>& a, const T* src_importance, const Context& ctx) {
  Corners<T> c;
  c.per = a.geometry.num_corners();
  const int64_t E = a.num_edges;
  int32_t* cell = ctx.scratch->get<int32_t>(E * c.per);
  T* weight = ctx.scratch->get<T>(E * c.per);
  int64_t* row_of_edge = ctx.scratch->get<int64_t>(E);
  T* row_scale = nullptr;
  if (a.normalize) {
    row_scale = ctx.scratch->get<T>(a.num_out);
    row_scale_kernel<T><<<blocks_for(a.num_out), kThreads, 0, ctx.stream>>>(a.num_out, a.splits, a.edge_importance,
                                                                             row_scale);
    check_launch("dmcf::cuda row_scale_kernel");
  }
  const auto launch = [&](auto mapping) {
    constexpr impl::Mapping M = decltype(mapping)::value;
    corners_kernel<M, T, Index><<<blocks_for(E), kThreads, 0, ctx.stream>>>(
        a.geometry, a.num_out, E, a.splits, a.index, a.out_positions, a.inp_positions, a.extents, a.edge_importance,
        src_importance, row_scale, c.per, cell, weight, row_of_edge);
  };
  switch (a.geometry.mapping) {
    case impl::Mapping::Identity:
      launch(std::integral_constant<impl::Mapping, impl::Mapping::Identity>{});
      break;
    case impl::Mapping::BallToCubeRadial:
      launch(std::integral_constant<impl::Mapping, impl::Mapping::BallToCubeRadial>{});
      break;
    case impl::Mapping::BallToCubeVolumePreserving:
      launch(std::integral_constant<impl::Mapping, impl::Mapping::BallToCubeVolumePreserving>{});
      break;
  }
  check_launch("dmcf::cuda corners_kernel");
  c.cell = cell;
  c.weight = weight;
  c.row_of_edge = row_of_edge;
  return c;
}

template <typename I>
__global__ void iota_kernel(int64_t n, I* out) {
  const int64_t i = int64_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i < n) out[i] = static_cast<I>(i);
}

template <typename Key>
__global__ void inverted_rows_kernel(int64_t num_edges, int64_t num_sources, const Key* sorted_src,
                                     const int64_t* edge_id, const int64_t* row_of_edge, int64_t* inv_src,
                                     int64_t* inv_splits) {
  const int64_t i = int64_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i < num_edges) inv_src[i] = row_of_edge[edge_id[i]];
  if (i <= num_sources) inv_splits[i] = lower_bound(sorted_src, num_edges, static_cast<Key>(i));
}

// Transposed lists: for each source, the rows that read it, ascending (the CPU's invert).
template <typename Index>
Lists<int64_t> invert(const Lists<Index>& list, const int64_t* row_of_edge, int64_t num_edges, int64_t num_sources,
                      const Context& ctx) {
  using Key = std::make_unsigned_t<Index>;  // indices are validated non-negative: same bits, fewer to sort
  const int n = checked_int(num_edges, "dmcf::cuda invert: edges");
  int end_bit = 1;
  while (end_bit < int(8 * sizeof(Key)) && (uint64_t(1) << end_bit) <= uint64_t(num_sources)) ++end_bit;
  int64_t* ids = ctx.scratch->get<int64_t>(num_edges);
  int64_t* edge_id = ctx.scratch->get<int64_t>(num_edges);
  Key* sorted_src = ctx.scratch->get<Key>(num_edges);
  int64_t* inv_src = ctx.scratch->get<int64_t>(num_edges);
  int64_t* inv_splits = ctx.scratch->get<int64_t>(num_sources + 1);
  iota_kernel<int64_t><<<blocks_for(num_edges), kThreads, 0, ctx.stream>>>(num_edges, ids);
  check_launch("dmcf::cuda iota_kernel");
  const Key* keys = reinterpret_cast<const Key*>(list.src);
  cub_call(ctx, "cub::DeviceRadixSort::SortPairs (invert)", [&](void* temp, size_t& bytes) {
    return cub::DeviceRadixSort::SortPairs(temp, bytes, keys, sorted_src, ids, edge_id, n, 0, end_bit, ctx.stream);
  });
  inverted_rows_kernel<Key><<<blocks_for(std::max(num_edges, num_sources + 1)), kThreads, 0, ctx.stream>>>(
      num_edges, num_sources, sorted_src, edge_id, row_of_edge, inv_src, inv_splits);
  check_launch("dmcf::cuda inverted_rows_kernel");
  return {num_sources, inv_splits, inv_src, edge_id};
}

constexpr int kRowsPerBlock = 8;  // one warp per row

// Adds the weighted features of the edges of row r into out[cell * C + c]; lane handles c = lane, lane + 32, ...
// A warp owns its row, so there are no atomics and the summation order is fixed.
template <typename T, typename Index>
__device__ __forceinline__ void accumulate_row(int64_t r, int lane, const Lists<Index>& list,
                                               const Corners<T>& corners, const Features<T>& f, T* out) {
  const int C = f.channels, per = corners.per;
  const T* own = f.mode == FeatureMode::Source ? nullptr : f.row + r * C;
  for (int64_t e = list.splits[r]; e < list.splits[r + 1]; ++e) {
    const int64_t id = (list.edge_id ? list.edge_id[e] : e) * per;
    const T* source = f.mode == FeatureMode::Row ? nullptr : f.src + int64_t(list.src[e]) * C;
    T w[impl::kMaxCorners];
    int32_t k_cell[impl::kMaxCorners];
    for (int k = 0; k < per; ++k) {
      w[k] = corners.weight[id + k];
      k_cell[k] = corners.cell[id + k];
    }
    for (int c = lane; c < C; c += 32) {
      const T v = f.mode == FeatureMode::Source ? source[c] : f.mode == FeatureMode::Row ? own[c] : source[c] + own[c];
      for (int k = 0; k < per; ++k)
        if (w[k] != T(0)) out[int64_t(k_cell[k]) * C + c] += w[k] * v;
    }
  }
}

// The im2col rows of [first, first + count) in a: each warp sums its row in shared memory, then stores all of it
// (zeros included), so a needs no clearing and every entry is written once, coalesced.
template <typename T, typename Index>
__global__ void im2col_shared_kernel(int64_t first, int64_t count, Lists<Index> list, Corners<T> corners,
                                     Features<T> f, int64_t width, int rows_per_block, T* a) {
  extern __shared__ unsigned char shared_bytes[];
  const int warp = threadIdx.x / 32, lane = threadIdx.x % 32;
  const int64_t rl = int64_t(blockIdx.x) * rows_per_block + warp;
  if (rl >= count) return;  // the whole warp
  T* row = reinterpret_cast<T*>(shared_bytes) + int64_t(warp) * width;
  for (int64_t i = lane; i < width; i += 32) row[i] = T(0);
  __syncwarp();
  accumulate_row(first + rl, lane, list, corners, f, row);
  __syncwarp();
  T* out = a + rl * width;
  for (int64_t i = lane; i < width; i += 32) out[i] = row[i];
}

// The same in global memory, for rows too wide for shared memory; a is zero on entry.
template <typename T, typename Index>
__global__ void im2col_kernel(int64_t first, int64_t count, Lists<Index> list, Corners<T> corners, Features<T> f,
                              int64_t width, T* a) {
  const int64_t rl = int64_t(blockIdx.x) * kRowsPerBlock + threadIdx.x / 32;
  if (rl >= count) return;
  accumulate_row(first + rl, int(threadIdx.x % 32), list, corners, f, a + rl * width);
}

// Rows per im2col chunk: at most kChunkElements entries of scratch.
constexpr int64_t kChunkElements = int64_t(1) << 24;

inline int64_t chunk_rows(int64_t rows, int64_t width) {
  return std::max<int64_t>(1, std::min<int64_t>(rows, kChunkElements / std::max<int64_t>(width, 1)));
}

// Shared memory per block of the shared-memory im2col: 64 KB keeps three blocks resident per SM.
constexpr int64_t kSharedBytes = 64 << 10;

template <typename T, typename Index>
void fill_im2col(const Lists<Index>& list, const Corners<T>& corners, const Features<T>& f, int64_t width,
                 int64_t first, int64_t count, T* a, const Context& ctx) {
  const int64_t row_bytes = width * int64_t(sizeof(T));
  const int rows_per_block = static_cast<int>(std::min<int64_t>(kRowsPerBlock, kSharedBytes / row_bytes));
  if (rows_per_block >= 2) {  // else too few warps per block to be worth it: the global variant
    const int bytes = static_cast<int>(rows_per_block * row_bytes);
    const auto kernel = im2col_shared_kernel<T, Index>;
    check(cudaFuncSetAttribute(kernel, cudaFuncAttributeMaxDynamicSharedMemorySize, bytes),
          "cudaFuncSetAttribute (im2col_shared_kernel)");
    kernel<<<blocks_for(count, rows_per_block), 32 * rows_per_block, bytes, ctx.stream>>>(
        first, count, list, corners, f, width, rows_per_block, a);
    check_launch("dmcf::cuda im2col_shared_kernel");
    return;
  }
  check(cudaMemsetAsync(a, 0, size_t(count * width) * sizeof(T), ctx.stream), "cudaMemsetAsync (im2col)");
  im2col_kernel<T, Index><<<blocks_for(count, kRowsPerBlock), 32 * kRowsPerBlock, 0, ctx.stream>>>(
      first, count, list, corners, f, width, a);
  check_launch("dmcf::cuda im2col_kernel");
}

// The im2col of the rows in chunks that fit the scratch memory: gemm(h, a, k, first, count) is called per chunk
// with a = the [count, k] im2col (k = cells * channels) of rows first..first+count-1.
template <typename T, typename Index, typename Gemm>
void for_each_im2col_chunk(const Lists<Index>& list, const Corners<T>& corners, const Features<T>& f, int cells,
                           const Context& ctx, Gemm&& gemm_chunk) {
  const int64_t width = int64_t(cells) * f.channels;
  const int k = checked_int(width, "dmcf::cuda im2col width (cells * channels)");
  const int64_t chunk = chunk_rows(list.rows, width);
  T* a = ctx.scratch->get<T>(chunk * width);
  const cublasHandle_t h = blas_handle(ctx.stream);
  for (int64_t first = 0; first < list.rows; first += chunk) {
    const int64_t count = std::min(chunk, list.rows - first);
    fill_im2col(list, corners, f, width, first, count, a, ctx);
    gemm_chunk(h, static_cast<const T*>(a), k, first, count);
  }
}

// out[r] += sum over the edges of row r, corners c: weight * filters[cell_c]^T feature(edge).
// filters: [cells, C, cout] row-major; out: [rows, cout].
template <typename T, typename Index>
void apply(const Lists<Index>& list, const Corners<T>& corners, const Features<T>& f, int cells, const T* filters,
           int cout, T* out, const Context& ctx) {
  if (list.rows == 0 || f.channels == 0 || cout == 0) return;
  const T one = T(1);
  for_each_im2col_chunk(list, corners, f, cells, ctx, [&](cublasHandle_t h, const T* a, int k, int64_t first,
                                                          int64_t count) {
    // Row-major out[count, cout] += a[count, width] x filters[width, cout]: cuBLAS sees the column-major
    // transposes, out^T = filters^T a^T.
    check_blas(gemm(h, CUBLAS_OP_N, CUBLAS_OP_N, cout, int(count), k, &one, filters, cout, a, k, &one,
                    out + first * cout, cout),
               "cublas gemm (apply)");
  });
}

// grad_filters[cell, :, :] += sum over rows and edges: (weight * feature(edge)) grad_out[r]^T, i.e.
// grad_filters [cells * C, cout] += im2col^T x grad_out, accumulated chunk after chunk by cuBLAS.
template <typename T, typename Index>
void filter_gradient(const Lists<Index>& list, const Corners<T>& corners, const Features<T>& f, int cells,
                     const T* grad_out, int cout, T* grad_filters, const Context& ctx) {
  if (list.rows == 0 || f.channels == 0 || cout == 0) return;
  const T one = T(1);
  for_each_im2col_chunk(list, corners, f, cells, ctx, [&](cublasHandle_t h, const T* a, int k, int64_t first,
                                                          int64_t count) {
    // Row-major grad_filters[width, cout] += a^T[width, count] x grad_out[count, cout]; column-major:
    // grad_filters^T (cout x width) += grad_out^T (cout x count) x a (count x width).
    check_blas(gemm(h, CUBLAS_OP_N, CUBLAS_OP_T, cout, k, int(count), &one, grad_out + first * cout, cout, a, k,
                    &one, grad_filters, cout),
               "cublas gemm (filter gradient)");
  });
}

}  // namespace dmcf::cuda::detail
