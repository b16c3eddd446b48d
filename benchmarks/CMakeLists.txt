# Benchmarks are programs (build/bin/bench_*), not ctest tests; their figures go into docs/benchmarks.md. They
# include their shared headers (median_ms.h, cuda/gpu_timing.h) from here and the tests' helpers (tests/support)
# from tests/.
include_directories(${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests)
foreach(dir kernels data sph train cuda export render)
  add_subdirectory(${dir})
endforeach()
