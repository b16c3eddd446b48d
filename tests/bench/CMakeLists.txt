# Benchmarks are programs (build/bin/bench_*), not ctest tests; their figures go into docs/benchmarks.md.
foreach(dir ops formats sph train cuda)
  add_subdirectory(${dir})
endforeach()
