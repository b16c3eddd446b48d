// What every kernels/cuda/*.cu shares: error checks that throw std::runtime_error naming the kernel or call,
// launch sizes, and CUB calls with their temporary storage from the call's scratch allocator.
#pragma once

#include <cuda_runtime.h>

#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "cuda/launch.h"

namespace dmcf::cuda::detail {

inline void check(cudaError_t status, const char* what) {
  if (status != cudaSuccess)
    throw std::runtime_error(std::string("dmcf CUDA: ") + what + ": " + cudaGetErrorName(status) + " (" +
                             cudaGetErrorString(status) + ")");
}

// After every kernel launch: a bad configuration or an earlier asynchronous fault surfaces here.
inline void check_launch(const char* kernel) { check(cudaGetLastError(), kernel); }

constexpr int kThreads = 256;

inline unsigned blocks_for(int64_t n, int per_block = kThreads) {
  const int64_t b = (n + per_block - 1) / per_block;
  return static_cast<unsigned>(b < 1 ? 1 : b);
}

// CUB and cuBLAS take int sizes here; larger problems are refused instead of silently truncated.
inline int checked_int(int64_t n, const char* what) {
  if (n < 0 || n > std::numeric_limits<int>::max())
    throw std::runtime_error(std::string("dmcf CUDA: ") + what + ": " + std::to_string(n) +
                             " exceeds the 2^31 - 1 the CUDA kernels support");
  return static_cast<int>(n);
}

// Runs a CUB device algorithm twice: once for its temporary storage size, once for real.
template <typename F>
void cub_call(const Context& ctx, const char* what, F&& f) {
  size_t bytes = 0;
  check(f(static_cast<void*>(nullptr), bytes), what);
  void* temp = ctx.scratch->allocate(bytes > 0 ? bytes : 1);
  check(f(temp, bytes), what);
}

// The row of edge e in CSR splits [rows + 1]: the r with splits[r] <= e < splits[r + 1].
__device__ __forceinline__ int64_t row_of(const int64_t* splits, int64_t rows, int64_t e) {
  int64_t lo = 0, hi = rows;  // splits[lo] <= e < splits[hi]
  while (hi - lo > 1) {
    const int64_t mid = lo + (hi - lo) / 2;
    if (splits[mid] <= e)
      lo = mid;
    else
      hi = mid;
  }
  return lo;
}

// The first position in sorted[0, n) whose value is >= key.
template <typename K>
__device__ __forceinline__ int64_t lower_bound(const K* sorted, int64_t n, K key) {
  int64_t lo = 0, hi = n;
  while (lo < hi) {
    const int64_t mid = lo + (hi - lo) / 2;
    if (sorted[mid] < key)
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo;
}

}  // namespace dmcf::cuda::detail
