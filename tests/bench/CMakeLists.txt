# Benchmarks are programs (build/bin/bench_*), not ctest tests; their figures go into the README.
foreach(dir ops formats sph train cuda)
  add_subdirectory(${dir})
endforeach()
