# The CUDA kernels against the CPU ones (label cuda, tags [cuda]). Built in every configuration: without a CUDA
# device (or with a CPU-only LibTorch) each test case warns "no CUDA device: skipped" and passes.
dmcf_add_test(test_cuda_ops LABEL cuda SOURCES test_cuda_ops.cpp LIBS dmcf_core dmcf_ops dmcf_test_support)
