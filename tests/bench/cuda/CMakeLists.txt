# bench_cuda: the GPU figures of issue 8 (DMCF forward per frame, a training iteration, cconv vs cuBLAS GEMM).
add_executable(bench_cuda bench_cuda.cpp)
target_link_libraries(bench_cuda PRIVATE dmcf_train dmcf_scene dmcf_core dmcf_config dmcf_test_support dmcf_warnings)
target_include_directories(bench_cuda PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(bench_cuda PRIVATE DMCF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
