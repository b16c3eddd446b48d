// What the CUDA tests share. Catch2 2.13 has no SKIP: without a CUDA device (or with a CPU-only LibTorch) a
// test case warns "no CUDA device: skipped" and returns, so the CPU build passes; scripts/gpu_check.sh fails
// when it sees that warning on a GPU machine.
#pragma once

#include <ATen/ATen.h>
#include <catch2/catch.hpp>
#include <torch/cuda.h>

#define DMCF_REQUIRE_CUDA()             \
  do {                                  \
    if (!torch::cuda::is_available()) { \
      WARN("no CUDA device: skipped");  \
      return;                           \
    }                                   \
  } while (0)

namespace dmcf::test {

inline at::Tensor gpu(const at::Tensor& t) { return t.to(at::kCUDA); }

}  // namespace dmcf::test
