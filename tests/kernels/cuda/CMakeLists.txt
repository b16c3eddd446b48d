# The CUDA kernels against the CPU ones (label cuda, tags [cuda]). Built in every configuration: without a CUDA
# device (or with a CPU-only LibTorch) each test case warns "no CUDA device: skipped" and returns, which ctest
# reports as skipped. test_cuda_ops needs only the operator library (standalone/ builds it alone);
# test_cuda_model the framework.
dmcf_add_test(test_cuda_ops LABEL cuda SKIP_REGEX "no CUDA device: skipped"
  SOURCES test_cuda_ops.cpp LIBS dmcf_ops dmcf_test_support)
dmcf_add_test(test_cuda_model LABEL cuda SKIP_REGEX "no CUDA device: skipped"
  SOURCES test_cuda_model.cpp LIBS dmcf_export dmcf_model_file dmcf_core dmcf_test_support)
