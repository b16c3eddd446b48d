# Operator correctness tests: dmcf::ops::* against the naive reference in tests/support (cconv.md).
dmcf_add_test(test_ops LABEL ops
  SOURCES
    test_cconv.cpp
    test_ascc.cpp
    test_gradients.cpp
    test_neighbors.cpp
    test_errors.cpp
    test_larger.cpp
    test_engine_paths.cpp
    test_corners.cpp
    test_size_one_axes.cpp
    test_tiled_gemm.cpp
  LIBS dmcf_ops dmcf_test_support)
# test_tiled_gemm calls the engine's header-only GEMM directly.
target_include_directories(test_ops PRIVATE ${PROJECT_SOURCE_DIR}/kernels)
target_link_libraries(test_ops PRIVATE Eigen3::Eigen)

# Python interop: the schemas, argument names and defaults as torch.ops.dmcf.* sees them, from DMCF_PYTHON (the
# interpreter whose torch is the LibTorch built against).
add_test(NAME python_ops
  COMMAND ${DMCF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_python_ops.py $<TARGET_FILE:dmcf_ops>)
set_tests_properties(python_ops PROPERTIES LABELS "ops;python" ENVIRONMENT "OMP_NUM_THREADS=2")

# The CUDA kernels against the CPU ones, and the GPU path of the framework.
add_subdirectory(cuda)
