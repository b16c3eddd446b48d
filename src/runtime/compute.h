// Process-wide settings for CPU compute, applied once by every command and benchmark before it works.
#pragma once

namespace dmcf {

// threads (0: all cores) for LibTorch's intra-op pool, whose OpenMP threads the dmcf operators share.
// OpenBLAS keeps one thread: its workers spin after every call and took a core from the operators (a
// DMCF step ~20% slower on 2 cores); the GEMMs that matter run inside the operators, on Eigen. glibc keeps
// freed large buffers instead of unmapping them: every step allocates the same tensors again, and the
// page faults of fresh mappings were ~9% of a step.
void configure_compute(int threads);

}  // namespace dmcf
