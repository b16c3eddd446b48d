# Benchmarks are programs (build/bin/bench_*), not ctest tests; their figures go into the README.
foreach(dir ops formats sph)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
