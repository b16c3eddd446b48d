# The GPU figures: bench_cuda (DMCF forward per frame, a training iteration) and bench_cuda_ops (the
# operators beside the cuBLAS GEMM; it needs only the operator library, tests/kernels/cuda/standalone builds it
# alone).
add_executable(bench_cuda bench_cuda.cpp)
target_link_libraries(bench_cuda PRIVATE dmcf_train dmcf_scene dmcf_model_file dmcf_core dmcf_config dmcf_warnings)
target_compile_definitions(bench_cuda PRIVATE DMCF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_executable(bench_cuda_ops bench_cuda_ops.cpp)
target_link_libraries(bench_cuda_ops PRIVATE dmcf_ops dmcf_test_support dmcf_warnings)
