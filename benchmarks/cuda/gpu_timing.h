// What the GPU benchmarks share: timings that end each run with a device synchronisation.
#pragma once

#include <ATen/ATen.h>
#include <torch/cuda.h>

#include <functional>

#include "median_ms.h"

namespace dmcf::bench {

// Median ms of fn, each run followed by a device synchronisation (kernels run asynchronously).
inline double gpu_ms(const std::function<void()>& fn, int reps) {
  return dmcf::bench::median_ms(
      [&] {
        fn();
        torch::cuda::synchronize();
      },
      reps);
}

inline at::Tensor cuda(const at::Tensor& t) { return t.defined() ? t.to(at::kCUDA) : t; }

}  // namespace dmcf::bench
