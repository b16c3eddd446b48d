// CUDA kernel of dmcf::radius_search (torch-free; registered by radius_search_adapter.cpp): a uniform grid in
// device memory built by a radix sort of the points by cell, a count pass, a scan and a fill pass, then a
// segmented sort so that each row lists its neighbours by ascending index, exactly as the CPU's rows.
#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_scan.cuh>
#include <cub/device/device_segmented_sort.cuh>

#include <algorithm>
#include <cmath>

#include "cuda/device_util.cuh"

namespace dmcf::cuda {
namespace {

using detail::blocks_for;
using detail::check;
using detail::check_launch;
using detail::kThreads;

// The shape of the grid of kernels/cpu/neighbor_search.h (UniformGrid): same origin, cell size and cell
// indices. It lives in device memory, written by grid_shape_kernel, so that no host round trip sizes it.
template <typename T>
struct GridShape {
  T lo[3];
  T inv_cell;
  int64_t dims[3];
  int64_t num_cells;
};

template <typename T>
struct Grid {
  GridShape<T> shape;
  const int64_t* start;  // [cells + 1]: the sorted points of cell c are [start[c], start[c + 1])
  const int32_t* ids;    // point ids in cell order, ascending within a cell
  const T* sorted;       // their coordinates [n, 3]

  // floor((p - lo) * inv_cell) clamped to [lo_clamp, hi_clamp] before the integer conversion (far-away queries
  // must not overflow it).
  __device__ int64_t cell_of(T p, int a, int64_t lo_clamp, int64_t hi_clamp) const {
    T f = floor((p - shape.lo[a]) * shape.inv_cell);
    f = f < T(lo_clamp) ? T(lo_clamp) : (f > T(hi_clamp) ? T(hi_clamp) : f);
    return static_cast<int64_t>(f);
  }
  __device__ int64_t linear_cell(const T* p) const {
    const int64_t* dims = shape.dims;
    const int64_t x = cell_of(p[0], 0, 0, dims[0] - 1), y = cell_of(p[1], 1, 0, dims[1] - 1),
                  z = cell_of(p[2], 2, 0, dims[2] - 1);
    return (z * dims[1] + y) * dims[0] + x;
  }

  // Calls f(point id, point coordinates) for every point of the cells overlapping the box q +- r.
  template <typename F>
  __device__ void for_each_candidate(const T q[3], T r, F&& f) const {
    const int64_t* dims = shape.dims;
    int64_t clo[3], chi[3];
    for (int a = 0; a < 3; ++a) {
      clo[a] = cell_of(q[a] - r, a, -1, dims[a]);
      chi[a] = cell_of(q[a] + r, a, -1, dims[a]);
      clo[a] = clo[a] < 0 ? 0 : clo[a];
      chi[a] = chi[a] > dims[a] - 1 ? dims[a] - 1 : chi[a];
      if (clo[a] > chi[a]) return;
    }
    for (int64_t z = clo[2]; z <= chi[2]; ++z)
      for (int64_t y = clo[1]; y <= chi[1]; ++y) {
        const int64_t row = (z * dims[1] + y) * dims[0];
        for (int64_t s = start[row + clo[0]], e = start[row + chi[0] + 1]; s < e; ++s) f(ids[s], sorted + 3 * s);
      }
  }
};

// The CPU's squared distance, point minus query, including how GCC contracts it (-ffp-contract=fast, the default
// with -march=native on x86-64 with FMA): fma(dz, dz, fma(dx, dx, dy * dy)). Written out so that nvcc cannot
// contract it differently and borderline pairs fall on the same side of the radius.
template <typename T>
__device__ __forceinline__ T squared_distance(const T* p, const T* q) {
  const T dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
  return fma(dz, dz, fma(dx, dx, dy * dy));
}

constexpr int kBoxThreads = 256;

// The points' bounding box [lo, hi] (one block; min and max are exact in any order).
template <typename T>
__global__ void bounds_kernel(int64_t n, const T* points, T* box) {
  __shared__ T lo_s[3][kBoxThreads], hi_s[3][kBoxThreads];
  T lo[3] = {points[0], points[1], points[2]}, hi[3] = {points[0], points[1], points[2]};
  for (int64_t i = threadIdx.x; i < n; i += blockDim.x)
    for (int a = 0; a < 3; ++a) {
      const T v = points[3 * i + a];
      lo[a] = v < lo[a] ? v : lo[a];
      hi[a] = v > hi[a] ? v : hi[a];
    }
  for (int a = 0; a < 3; ++a) {
    lo_s[a][threadIdx.x] = lo[a];
    hi_s[a][threadIdx.x] = hi[a];
  }
  __syncthreads();
  for (int step = kBoxThreads / 2; step > 0; step /= 2) {
    if (int(threadIdx.x) < step)
      for (int a = 0; a < 3; ++a) {
        const T l = lo_s[a][threadIdx.x + step], h = hi_s[a][threadIdx.x + step];
        lo_s[a][threadIdx.x] = l < lo_s[a][threadIdx.x] ? l : lo_s[a][threadIdx.x];
        hi_s[a][threadIdx.x] = h > hi_s[a][threadIdx.x] ? h : hi_s[a][threadIdx.x];
      }
    __syncthreads();
  }
  if (threadIdx.x == 0)
    for (int a = 0; a < 3; ++a) {
      box[a] = lo_s[a][0];
      box[3 + a] = hi_s[a][0];
    }
}

// Cell = radius with the CPU's cell counts; a bounding box that would need more than max_cells cells gets
// larger cells (the CPU switches to its KD-tree there): the candidates grow, the rows stay the same. As a last
// resort one cell holds everything (inv_cell 0), which is still exact.
template <typename T>
__global__ void grid_shape_kernel(const T* box, T radius, int64_t max_cells, GridShape<T>* shape) {
  GridShape<T> g;
  for (int a = 0; a < 3; ++a) g.lo[a] = box[a];
  T cell = radius;
  for (int tries = 0; tries < 64; ++tries, cell *= T(2)) {
    g.inv_cell = T(1) / cell;
    double total = 1;
    bool fits = true;
    for (int a = 0; a < 3 && fits; ++a) {
      const double cells = floor(double(box[3 + a] - box[a]) * g.inv_cell) + 1;
      fits = cells <= double(max_cells);
      g.dims[a] = fits ? static_cast<int64_t>(cells) : 1;
      total *= cells;
    }
    if (fits && total <= double(max_cells)) {
      g.num_cells = static_cast<int64_t>(total);
      *shape = g;
      return;
    }
  }
  g.inv_cell = T(0);
  g.dims[0] = g.dims[1] = g.dims[2] = 1;
  g.num_cells = 1;
  *shape = g;
}

template <typename T>
__global__ void point_cells_kernel(const GridShape<T>* shape, int64_t n, const T* points, uint32_t* cell,
                                   int32_t* ids) {
  const int64_t i = int64_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i >= n) return;
  const Grid<T> g{*shape, nullptr, nullptr, nullptr};
  cell[i] = static_cast<uint32_t>(g.linear_cell(points + 3 * i));
  ids[i] = static_cast<int32_t>(i);
}

template <typename T>
__global__ void cell_start_kernel(const GridShape<T>* shape, int64_t n, const uint32_t* sorted_cells,
                                  const int32_t* ids, const T* points, int64_t* start, T* sorted) {
  const int64_t i = int64_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i <= shape->num_cells) start[i] = detail::lower_bound(sorted_cells, n, static_cast<uint32_t>(i));
  if (i < n)
    for (int a = 0; a < 3; ++a) sorted[3 * i + a] = points[3 * int64_t(ids[i]) + a];
}

template <typename T>
__global__ void count_kernel(const GridShape<T>* shape, Grid<T> g, int64_t m, const T* queries, T radius, T r2,
                             bool ignore_query_point, int64_t* counts) {
  const int64_t q = int64_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (q >= m) return;
  g.shape = *shape;
  const T* x = queries + 3 * q;
  int64_t count = 0;
  g.for_each_candidate(x, radius, [&](int32_t, const T* p) {
    if (squared_distance(p, x) > r2) return;
    if (ignore_query_point && p[0] == x[0] && p[1] == x[1] && p[2] == x[2]) return;
    ++count;
  });
  counts[q] = count;
}

template <typename T>
__global__ void fill_kernel(const GridShape<T>* shape, Grid<T> g, int64_t m, const T* queries, T radius, T r2,
                            bool ignore_query_point, const int64_t* splits, int32_t* index, T* distances) {
  const int64_t q = int64_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (q >= m) return;
  g.shape = *shape;
  const T* x = queries + 3 * q;
  int64_t o = splits[q];
  g.for_each_candidate(x, radius, [&](int32_t j, const T* p) {
    const T d2 = squared_distance(p, x);
    if (d2 > r2) return;
    if (ignore_query_point && p[0] == x[0] && p[1] == x[1] && p[2] == x[2]) return;
    index[o] = j;
    distances[o] = d2;
    ++o;
  });
}

}  // namespace

template <typename T>
void radius_search(const T* points, int64_t n, const T* queries, int64_t m, T radius, bool ignore_query_point,
                   int64_t* splits,
                   const std::function<std::pair<int32_t*, T*>(int64_t)>& alloc, const Context& ctx) {
  check(cudaMemsetAsync(splits, 0, size_t(m + 1) * sizeof(int64_t), ctx.stream), "cudaMemsetAsync (splits)");
  if (n == 0 || m == 0) {
    alloc(0);
    return;
  }
  const int num_points = detail::checked_int(n, "dmcf::cuda radius_search: points");
  const int num_queries = detail::checked_int(m, "dmcf::cuda radius_search: queries");
  // The grid's shape stays on the device; its arrays are sized for the most cells a shape may have.
  const int64_t max_cells = std::max<int64_t>(8 * n, 1 << 12);
  T* box = ctx.scratch->get<T>(6);
  GridShape<T>* shape = ctx.scratch->get<GridShape<T>>(1);
  bounds_kernel<T><<<1, kBoxThreads, 0, ctx.stream>>>(n, points, box);
  check_launch("dmcf::cuda bounds_kernel");
  grid_shape_kernel<T><<<1, 1, 0, ctx.stream>>>(box, radius, max_cells, shape);
  check_launch("dmcf::cuda grid_shape_kernel");

  uint32_t* cells = ctx.scratch->get<uint32_t>(n);
  uint32_t* sorted_cells = ctx.scratch->get<uint32_t>(n);
  int32_t* ids_in = ctx.scratch->get<int32_t>(n);
  int32_t* ids = ctx.scratch->get<int32_t>(n);
  int64_t* start = ctx.scratch->get<int64_t>(max_cells + 1);
  T* sorted = ctx.scratch->get<T>(3 * n);
  point_cells_kernel<T><<<blocks_for(n), kThreads, 0, ctx.stream>>>(shape, n, points, cells, ids_in);
  check_launch("dmcf::cuda point_cells_kernel");
  int end_bit = 1;
  while (end_bit < 32 && (uint64_t(1) << end_bit) <= uint64_t(max_cells)) ++end_bit;
  detail::cub_call(ctx, "cub::DeviceRadixSort::SortPairs (grid)", [&](void* temp, size_t& bytes) {
    return cub::DeviceRadixSort::SortPairs(temp, bytes, cells, sorted_cells, ids_in, ids, num_points, 0, end_bit,
                                           ctx.stream);
  });
  cell_start_kernel<T><<<blocks_for(std::max(n, max_cells + 1)), kThreads, 0, ctx.stream>>>(
      shape, n, sorted_cells, ids, points, start, sorted);
  check_launch("dmcf::cuda cell_start_kernel");
  const Grid<T> g{GridShape<T>{}, start, ids, sorted};  // the kernels read its shape from the device

  const T r2 = radius * radius;
  int64_t* counts = ctx.scratch->get<int64_t>(m);
  count_kernel<T><<<blocks_for(m), kThreads, 0, ctx.stream>>>(shape, g, m, queries, radius, r2, ignore_query_point,
                                                              counts);
  check_launch("dmcf::cuda count_kernel");
  detail::cub_call(ctx, "cub::DeviceScan::InclusiveSum (splits)", [&](void* temp, size_t& bytes) {
    return cub::DeviceScan::InclusiveSum(temp, bytes, counts, splits + 1, num_queries, ctx.stream);
  });
  int64_t num_edges = 0;
  check(cudaMemcpyAsync(&num_edges, splits + m, sizeof(int64_t), cudaMemcpyDeviceToHost, ctx.stream),
        "cudaMemcpyAsync (edge count)");
  check(cudaStreamSynchronize(ctx.stream), "cudaStreamSynchronize (edge count)");
  const std::pair<int32_t*, T*> out = alloc(num_edges);
  int32_t* index = out.first;
  T* distances = out.second;
  if (num_edges == 0) return;
  const int edges = detail::checked_int(num_edges, "dmcf::cuda radius_search: neighbour pairs");

  // Hits in grid order, then each row sorted by index (indices are unique within a row: any sort gives the
  // same rows).
  int32_t* unsorted_index = ctx.scratch->get<int32_t>(num_edges);
  T* unsorted_distances = ctx.scratch->get<T>(num_edges);
  fill_kernel<T><<<blocks_for(m), kThreads, 0, ctx.stream>>>(shape, g, m, queries, radius, r2, ignore_query_point,
                                                             splits, unsorted_index, unsorted_distances);
  check_launch("dmcf::cuda fill_kernel");
  if (distances) {
    detail::cub_call(ctx, "cub::DeviceSegmentedSort::SortPairs (rows)", [&](void* temp, size_t& bytes) {
      return cub::DeviceSegmentedSort::SortPairs(temp, bytes, unsorted_index, index, unsorted_distances, distances,
                                                 edges, num_queries, splits, splits + 1, ctx.stream);
    });
  } else {
    detail::cub_call(ctx, "cub::DeviceSegmentedSort::SortKeys (rows)", [&](void* temp, size_t& bytes) {
      return cub::DeviceSegmentedSort::SortKeys(temp, bytes, unsorted_index, index, edges, num_queries, splits,
                                                splits + 1, ctx.stream);
    });
  }
}

template void radius_search<float>(const float*, int64_t, const float*, int64_t, float, bool, int64_t*,
                                   const std::function<std::pair<int32_t*, float*>(int64_t)>&, const Context&);
template void radius_search<double>(const double*, int64_t, const double*, int64_t, double, bool, int64_t*,
                                    const std::function<std::pair<int32_t*, double*>(int64_t)>&, const Context&);

}  // namespace dmcf::cuda
