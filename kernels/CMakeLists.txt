# libdmcf_ops.so: the only library that registers operators (schema in ops.cpp).
add_library(dmcf_ops SHARED
  ops.cpp
  checks.cpp
  cpu/cconv.cpp
  cpu/ascc.cpp
  cpu/radius_search.cpp
  cpu/transpose_neighbors.cpp
  cpu/query_points.cpp
  cpu/matmul_precision.cpp
  autograd/cconv.cpp
  autograd/ascc.cpp
)
target_include_directories(dmcf_ops
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dmcf_ops PUBLIC ${TORCH_LIBRARIES} PRIVATE OpenMP::OpenMP_CXX Eigen3::Eigen dmcf_warnings)
target_compile_definitions(dmcf_ops PRIVATE EIGEN_DONT_PARALLELIZE)
# sqrt without errno lets the corner mapping vectorise; nothing here reads errno. Without floating-point
# traps (none is ever enabled here) conditional arithmetic may be computed unconditionally: the interpolation
# corners' loop vectorises only then. Neither changes a result.
target_compile_options(dmcf_ops PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-fno-math-errno -fno-trapping-math>)
# Programs that only load TorchScript files still need the registrations: keep the library linked.
target_link_options(dmcf_ops INTERFACE "LINKER:--no-as-needed")
set_target_properties(dmcf_ops PROPERTIES CXX_VISIBILITY_PRESET default)

# CUDA: torch-free kernel bodies (cuda/*.cu, nvcc only) and the torch-facing adapters that register them
# (cuda/*_adapter.cpp). See cmake/DmcfCuda.cmake for DMCF_WITH_CUDA and DMCF_HAVE_NVCC.
include(${CMAKE_CURRENT_LIST_DIR}/../cmake/DmcfCuda.cmake)
if(DMCF_HAVE_NVCC)
  add_library(dmcf_cuda_kernels OBJECT cuda/cconv.cu cuda/ascc.cu cuda/radius_search.cu cuda/query_points.cu)
  target_include_directories(dmcf_cuda_kernels PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  set_target_properties(dmcf_cuda_kernels PROPERTIES CUDA_STANDARD 17 CUDA_STANDARD_REQUIRED ON)
  target_compile_options(dmcf_cuda_kernels PRIVATE -Xcompiler=-Wall,-Wextra)
  target_link_libraries(dmcf_cuda_kernels PRIVATE CUDA::cudart)
  set(DMCF_CUDA_ADAPTERS cuda/cconv_adapter.cpp cuda/ascc_adapter.cpp cuda/radius_search_adapter.cpp
                         cuda/query_points_adapter.cpp)
  if(DMCF_WITH_CUDA)
    target_sources(dmcf_ops PRIVATE ${DMCF_CUDA_ADAPTERS})
    target_link_libraries(dmcf_ops PRIVATE dmcf_cuda_kernels CUDA::cudart CUDA::cublas)
    add_custom_target(dmcf_cuda_kernels_check)
    add_dependencies(dmcf_cuda_kernels_check dmcf_ops)
  else()
    # Compile-only with the CPU-only LibTorch: its headers carry c10/cuda but not the generated
    # c10/cuda/impl/cuda_cmake_macros.h, which C10_CUDA_NO_CMAKE_CONFIGURE_FILE skips.
    add_library(dmcf_cuda_adapters_check OBJECT ${DMCF_CUDA_ADAPTERS})
    target_include_directories(dmcf_cuda_adapters_check PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                               ${CMAKE_CURRENT_SOURCE_DIR}/include ${CUDAToolkit_INCLUDE_DIRS})
    target_compile_definitions(dmcf_cuda_adapters_check PRIVATE C10_CUDA_NO_CMAKE_CONFIGURE_FILE)
    target_link_libraries(dmcf_cuda_adapters_check PRIVATE ${TORCH_LIBRARIES} dmcf_warnings)
    add_custom_target(dmcf_cuda_kernels_check ALL)
    add_dependencies(dmcf_cuda_kernels_check dmcf_cuda_kernels dmcf_cuda_adapters_check)
  endif()
endif()
