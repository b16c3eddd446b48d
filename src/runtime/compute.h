// Process-wide settings for CPU compute, applied once by every command and benchmark before it works.
#pragma once

#include <string>

namespace dmcf {

// threads (0: all cores) for LibTorch's intra-op pool, whose OpenMP threads the dmcf operators share.
// OpenBLAS keeps one thread: its workers spin after every call and took a core from the operators (a
// DMCF step ~20% slower on 2 cores); the GEMMs that matter run inside the operators, on Eigen. glibc keeps
// freed large buffers instead of unmapping them: every step allocates the same tensors again, and the
// page faults of fresh mappings were ~9% of a step. precision: of the convolutions' dense forward products,
// "float32" or "bfloat16" (dmcf::ops::set_matmul_precision; std::invalid_argument where the build lacks it).
void configure_compute(int threads, const std::string& precision = "float32");

}  // namespace dmcf
