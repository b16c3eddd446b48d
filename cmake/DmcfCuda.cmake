# CUDA support of the operator library (included by kernels/CMakeLists.txt, after find_package(Torch)).
#   DMCF_WITH_CUDA  build and register the CUDA kernels; ON by default when the LibTorch found has CUDA.
#   DMCF_HAVE_NVCC  nvcc was found: kernels/cuda/*.cu are compiled (with a CPU-only LibTorch as the target
#                   dmcf_cuda_kernels_check, compile-only, so CI sees CUDA compile errors without a GPU).
# The GPU architectures: TORCH_CUDA_ARCH_LIST (cmake/DmcfDependencies.cmake) with a CUDA LibTorch, whose CMake
# config then turns CMAKE_CUDA_ARCHITECTURES off; CMAKE_CUDA_ARCHITECTURES (default 90) for the compile check.
option(DMCF_WITH_CUDA "Build the CUDA kernels of the operators (needs a LibTorch with CUDA)" ${DMCF_TORCH_HAS_CUDA})
if(DMCF_WITH_CUDA AND NOT DMCF_TORCH_HAS_CUDA)
  message(FATAL_ERROR "dmcf: DMCF_WITH_CUDA=ON needs a LibTorch built with CUDA; the one found "
                      "(${Torch_DIR}, ${Torch_VERSION}) has none. Point CMAKE_PREFIX_PATH at one, e.g. "
                      "python3 -c 'import torch; print(torch.utils.cmake_prefix_path)'")
endif()

# nvcc: CMAKE_CUDA_COMPILER or CUDACXX if given, else PATH, CUDA_HOME, /usr/local/cuda.
if(NOT CMAKE_CUDA_COMPILER AND NOT DEFINED ENV{CUDACXX})
  find_program(DMCF_NVCC nvcc HINTS ENV CUDA_HOME PATH_SUFFIXES bin PATHS /usr/local/cuda/bin)
  if(DMCF_NVCC)
    set(CMAKE_CUDA_COMPILER ${DMCF_NVCC})
  endif()
endif()
include(CheckLanguage)
check_language(CUDA)
if(CMAKE_CUDA_COMPILER)
  set(DMCF_HAVE_NVCC ON)
  if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
    set(CMAKE_CUDA_ARCHITECTURES 90)
  endif()
  enable_language(CUDA)
  find_package(CUDAToolkit REQUIRED)
  if(DMCF_TORCH_HAS_CUDA)
    set(DMCF_CUDA_ARCHS "${TORCH_CUDA_ARCH_LIST}")
  else()
    set(DMCF_CUDA_ARCHS "${CMAKE_CUDA_ARCHITECTURES}")
  endif()
  message(STATUS "dmcf: nvcc ${CMAKE_CUDA_COMPILER_VERSION}, CUDA architectures ${DMCF_CUDA_ARCHS}, "
                 "CUDA kernels registered: ${DMCF_WITH_CUDA}")
else()
  set(DMCF_HAVE_NVCC OFF)
  if(DMCF_WITH_CUDA)
    message(FATAL_ERROR "dmcf: DMCF_WITH_CUDA=ON but no nvcc found (set CUDACXX or CMAKE_CUDA_COMPILER)")
  endif()
  message(STATUS "dmcf: no nvcc found: the CUDA kernels and dmcf_cuda_kernels_check are not built")
endif()
