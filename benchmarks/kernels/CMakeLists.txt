add_executable(bench_ops bench_ops.cpp)
target_link_libraries(bench_ops PRIVATE dmcf_ops dmcf_test_support OpenMP::OpenMP_CXX dmcf_warnings)
target_include_directories(bench_ops PRIVATE ${PROJECT_SOURCE_DIR}/kernels)
