#include "runtime/compute.h"

#include <ATen/Parallel.h>
#include <c10/util/Exception.h>
#include <dlfcn.h>

#include "dmcf/ops.h"

#include <algorithm>
#include <stdexcept>
#include <thread>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace dmcf {

void configure_compute(int threads, const std::string& precision) {
  try {
    ops::set_matmul_precision(precision);
  } catch (const c10::Error& e) {
    throw std::invalid_argument(e.what_without_backtrace());
  }
  at::set_num_threads(threads > 0 ? threads : int(std::max(1u, std::thread::hardware_concurrency())));
  // Looked up at run time: LibTorch may come with another BLAS (MKL in pip wheels), then this is a no-op.
  using SetThreads = void (*)(int);
  if (const auto set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) set(1);
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 256 << 20);  // buffers up to 256 MB come from the heap...
  mallopt(M_TRIM_THRESHOLD, 1 << 30);    // ...which keeps up to 1 GB of freed memory for reuse
  mallopt(M_TOP_PAD, 64 << 20);
#endif
}

}  // namespace dmcf
