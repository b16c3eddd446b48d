# LibTorch: Debian 12's libtorch-dev (1.13) by default, or pip's torch (2.x) through
# CMAKE_PREFIX_PATH=$(python -c 'import torch; print(torch.utils.cmake_prefix_path)') (scripts/setup.sh --torch
# pip sets it up). Sets DMCF_TORCH_HAS_CUDA, DMCF_TORCH_LIB_DIR (pip's torch/lib, else unset) and DMCF_PYTHON.
# Included by cmake/DmcfDependencies.cmake and tests/kernels/cuda/standalone.
#
# Torch's CMake config of a CUDA build picks the GPU architectures of every CUDA source from
# TORCH_CUDA_ARCH_LIST (it overrides CMAKE_CUDA_ARCHITECTURES); without it, it compiles for ten architectures.
# The default: sm_90 (H100, H200) plus its PTX, which newer GPUs compile when they load the library.
set(DMCF_CUDA_ARCH_LIST "9.0+PTX" CACHE STRING "GPU architectures of the CUDA kernels (TORCH_CUDA_ARCH_LIST form)")
if(NOT DEFINED TORCH_CUDA_ARCH_LIST AND NOT DEFINED ENV{TORCH_CUDA_ARCH_LIST})
  set(TORCH_CUDA_ARCH_LIST ${DMCF_CUDA_ARCH_LIST})
endif()
# Torch's config finds its libraries with find_library, which searches the system's directories before its
# own: a pip torch on a machine with Debian's libtorch-dev would link Debian's libc10.so (1.13) beside its own
# libtorch. Its libraries are named here, from the directory of the config that find_package(Torch) will read.
set(DMCF_TORCH_CONFIG_DIRS ${Torch_DIR})
foreach(prefix ${CMAKE_PREFIX_PATH})
  list(APPEND DMCF_TORCH_CONFIG_DIRS "${prefix}/Torch")
endforeach()
unset(DMCF_TORCH_LIB_DIR)
foreach(dir ${DMCF_TORCH_CONFIG_DIRS})
  get_filename_component(lib "${dir}/../../../lib" ABSOLUTE)
  if(EXISTS "${dir}/TorchConfig.cmake" AND EXISTS "${lib}/libc10.so")
    set(DMCF_TORCH_LIB_DIR ${lib})
    foreach(name c10 c10_cuda torch torch_cpu torch_cuda)
      if(EXISTS "${lib}/lib${name}.so")
        set(${name}_LIBRARY "${lib}/lib${name}.so" CACHE FILEPATH "LibTorch's lib${name}.so" FORCE)
      endif()
    endforeach()
    break()
  endif()
endforeach()
find_package(Torch REQUIRED)
if(TARGET torch_cuda OR TARGET c10_cuda OR TORCH_CUDA_LIBRARIES)
  set(DMCF_TORCH_HAS_CUDA ON)
else()
  set(DMCF_TORCH_HAS_CUDA OFF)
endif()
# The interpreter of the Python tests: one whose torch is this LibTorch (a virtual environment's, or Debian's).
if(Torch_DIR MATCHES "^(.*)/lib/python3[^/]*/site-packages/torch/")
  set(DMCF_DEFAULT_PYTHON "${CMAKE_MATCH_1}/bin/python3")
else()
  set(DMCF_DEFAULT_PYTHON /usr/bin/python3)
endif()
set(DMCF_PYTHON ${DMCF_DEFAULT_PYTHON} CACHE FILEPATH "Python with the torch of this LibTorch, for the Python tests")
