// CUDA kernel of dmcf::query_points (torch-free; registered by query_points_adapter.cpp): the voxel-lattice
// corners of kernels/cpu/voxel_lattice.h, packed into one integer key per corner in (z, y, x) order, radix
// sorted and deduplicated on the device. The arithmetic follows the CPU's step by step (a sequential double
// sum for the centre, the same divisions, the same fused multiply-add for the positions) so that both give the
// same points in the same order. One host synchronisation: the number of points.
#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_select.cuh>

#include <climits>
#include <cmath>

#include "cuda/device_util.cuh"

namespace dmcf::cuda {
namespace {

using detail::blocks_for;
using detail::check;
using detail::check_launch;
using detail::kThreads;

struct Voxel {
  double size[3];  // 0: axis not gridded
};

// The centre is the mean in point order, summed in double like the CPU's loop (one thread: the same rounding).
template <typename T>
__global__ void centre_kernel(int64_t n, const T* points, double* centre) {
  double c[3] = {0, 0, 0};
  for (int64_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) c[a] += points[3 * i + a];
  for (int a = 0; a < 3; ++a) centre[a] = c[a] / double(n);
}

__global__ void bounds_init_kernel(long long* bounds) {
  for (int a = 0; a < 3; ++a) {
    bounds[a] = LLONG_MAX;
    bounds[3 + a] = LLONG_MIN;
  }
}

// The voxel of point i shifted by band b (-0.1 for b = 0, +0.1 for b = 1): cells[3 * (2i + b) + a]; bounds
// collects the per-axis minimum and maximum.
template <typename T>
__global__ void band_cells_kernel(int64_t n, const T* points, const double* centre, Voxel v, long long* cells,
                                  long long* bounds) {
  const int64_t t = int64_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (t >= 2 * n) return;
  const int64_t i = t / 2;
  const double band = t % 2 == 0 ? -0.1 : 0.1;
  for (int a = 0; a < 3; ++a) {
    const long long c =
        v.size[a] > 0 ? static_cast<long long>(floor((double(points[3 * i + a]) - centre[a]) / v.size[a] + band)) : 0;
    cells[3 * t + a] = c;
    atomicMin(&bounds[a], c);
    atomicMax(&bounds[3 + a], c);
  }
}

// Lattice extent: cells min..max plus the corner offset 1 along gridded axes. Computed on the device
// (packing_kernel) so that only the final point count crosses to the host.
struct Packing {
  long long lo[3];
  unsigned long long dims[3];
  unsigned long long unused;  // the key of corners that do not exist (offsets along ungridded axes): past all
  bool too_large;             // more than 2^63 lattice cells: refused
};

__global__ void packing_kernel(const long long* bounds, Voxel v, Packing* packing) {
  Packing p;
  double total = 1;
  for (int a = 0; a < 3; ++a) {
    p.lo[a] = bounds[a];
    p.dims[a] = static_cast<unsigned long long>(bounds[3 + a] - bounds[a]) + (v.size[a] > 0 ? 2 : 1);
    total *= double(p.dims[a]);
  }
  p.too_large = !(total < 9.0e18);
  p.unused = p.too_large ? 0 : p.dims[0] * p.dims[1] * p.dims[2];
  *packing = p;
}

__global__ void corner_keys_kernel(int64_t n2, const long long* cells, Voxel v, const Packing* packing,
                                   unsigned long long* keys) {
  const int64_t k = int64_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (k >= 8 * n2) return;
  const Packing& p = *packing;
  const int64_t t = k / 8;
  const int corner = int(k % 8);
  unsigned long long key = 0;
  bool used = true;
  for (int a = 2; a >= 0; --a) {  // z-major
    const int bit = (corner >> a) & 1;
    if (bit && v.size[a] <= 0) used = false;
    key = key * p.dims[a] + static_cast<unsigned long long>(cells[3 * t + a] + bit - p.lo[a]);
  }
  keys[k] = used ? key : p.unused;
}

// The number of lattice points: the distinct keys, less the one of the non-existent corners (it sorts last);
// -1 when the lattice is too large.
__global__ void count_kernel(const unsigned long long* unique, const int* num_unique, const Packing* packing,
                             long long* count) {
  const int u = *num_unique;
  *count = packing->too_large ? -1 : u - (u > 0 && unique[u - 1] == packing->unused ? 1 : 0);
}

template <typename T>
__global__ void decode_kernel(int64_t count, const unsigned long long* keys, const double* centre, Voxel v,
                              const Packing* packing, T* out) {
  const int64_t i = int64_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i >= count) return;
  const Packing& p = *packing;
  unsigned long long key = keys[i];
  for (int a = 0; a < 3; ++a) {
    const long long c = static_cast<long long>(key % p.dims[a]) + p.lo[a];
    key /= p.dims[a];
    // The CPU computes double(c) * voxel + centre, which GCC contracts into one fused multiply-add.
    out[3 * i + a] = static_cast<T>(v.size[a] > 0 ? fma(double(c), v.size[a], centre[a]) : centre[a]);
  }
}

}  // namespace

template <typename T>
void query_points(const T* points, int64_t n, const double voxel[3], const std::function<T*(int64_t)>& alloc,
                  const Context& ctx) {
  if (n == 0) {
    alloc(0);
    return;
  }
  const Voxel v{{voxel[0], voxel[1], voxel[2]}};
  const int64_t n2 = 2 * n, num_keys = 8 * n2;
  const int items = detail::checked_int(num_keys, "dmcf::cuda query_points: lattice corners");
  double* centre = ctx.scratch->get<double>(3);
  long long* bounds = ctx.scratch->get<long long>(6);
  long long* cells = ctx.scratch->get<long long>(3 * n2);
  centre_kernel<T><<<1, 1, 0, ctx.stream>>>(n, points, centre);
  check_launch("dmcf::cuda centre_kernel");
  bounds_init_kernel<<<1, 1, 0, ctx.stream>>>(bounds);
  check_launch("dmcf::cuda bounds_init_kernel");
  band_cells_kernel<T><<<blocks_for(n2), kThreads, 0, ctx.stream>>>(n, points, centre, v, cells, bounds);
  check_launch("dmcf::cuda band_cells_kernel");
  Packing* packing = ctx.scratch->get<Packing>(1);
  packing_kernel<<<1, 1, 0, ctx.stream>>>(bounds, v, packing);
  check_launch("dmcf::cuda packing_kernel");

  unsigned long long* keys = ctx.scratch->get<unsigned long long>(num_keys);
  unsigned long long* sorted = ctx.scratch->get<unsigned long long>(num_keys);
  unsigned long long* unique = ctx.scratch->get<unsigned long long>(num_keys);
  int* num_unique = ctx.scratch->get<int>(1);
  long long* num_points = ctx.scratch->get<long long>(1);
  corner_keys_kernel<<<blocks_for(num_keys), kThreads, 0, ctx.stream>>>(n2, cells, v, packing, keys);
  check_launch("dmcf::cuda corner_keys_kernel");
  detail::cub_call(ctx, "cub::DeviceRadixSort::SortKeys (lattice)", [&](void* temp, size_t& bytes) {
    return cub::DeviceRadixSort::SortKeys(temp, bytes, keys, sorted, items, 0, 64, ctx.stream);
  });
  detail::cub_call(ctx, "cub::DeviceSelect::Unique (lattice)", [&](void* temp, size_t& bytes) {
    return cub::DeviceSelect::Unique(temp, bytes, sorted, unique, num_unique, items, ctx.stream);
  });
  count_kernel<<<1, 1, 0, ctx.stream>>>(unique, num_unique, packing, num_points);
  check_launch("dmcf::cuda count_kernel");
  long long count = 0;
  check(cudaMemcpyAsync(&count, num_points, sizeof count, cudaMemcpyDeviceToHost, ctx.stream),
        "cudaMemcpyAsync (lattice size)");
  check(cudaStreamSynchronize(ctx.stream), "cudaStreamSynchronize (lattice size)");
  if (count < 0) throw std::runtime_error("dmcf CUDA: query_points: the lattice spans more than 2^63 cells");
  T* out = alloc(count);
  if (count == 0) return;
  decode_kernel<T><<<blocks_for(count), kThreads, 0, ctx.stream>>>(count, unique, centre, v, packing, out);
  check_launch("dmcf::cuda decode_kernel");
}

template void query_points<float>(const float*, int64_t, const double[3], const std::function<float*(int64_t)>&,
                                  const Context&);
template void query_points<double>(const double*, int64_t, const double[3], const std::function<double*(int64_t)>&,
                                   const Context&);

}  // namespace dmcf::cuda
