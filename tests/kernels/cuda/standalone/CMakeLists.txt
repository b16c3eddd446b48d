# The operators alone, for a GPU machine that lacks the framework's dependencies (yaml-cpp, HDF5, cairo, ...):
# builds libdmcf_ops (CPU and CUDA kernels, kernels/CMakeLists.txt), test_cuda_ops and bench_cuda_ops with
# nothing but LibTorch, nvcc, OpenMP and three header-only libraries (Eigen 3, nanoflann, Catch2 2). Headers the
# system lacks come from DMCF_DEPS_INCLUDE, a folder holding eigen3/, nanoflann.hpp and catch2/ (the include/
# of the bundle that `scripts/gpu_check.sh --prepare` makes on a Debian machine). scripts/gpu_check.sh falls
# back to this when the bundle's programs do not load on the GPU machine.
cmake_minimum_required(VERSION 3.18)
project(dmcf_ops_standalone LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

get_filename_component(DMCF_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../../../.. ABSOLUTE)
set(DMCF_DEPS_INCLUDE "" CACHE PATH "A folder with eigen3/, nanoflann.hpp and catch2/ for what the system lacks")
include(${DMCF_ROOT}/cmake/DmcfOptions.cmake)

include(${DMCF_ROOT}/cmake/DmcfTorch.cmake)
find_package(OpenMP REQUIRED)
if(DMCF_DEPS_INCLUDE)
  include_directories(SYSTEM ${DMCF_DEPS_INCLUDE})  # nanoflann.hpp, catch2/catch.hpp
endif()
find_package(Eigen3 3.3 NO_MODULE QUIET)
if(NOT TARGET Eigen3::Eigen)
  find_path(DMCF_EIGEN_INCLUDE Eigen/Core HINTS ${DMCF_DEPS_INCLUDE}/eigen3 PATH_SUFFIXES eigen3 REQUIRED)
  add_library(Eigen3::Eigen INTERFACE IMPORTED)
  set_target_properties(Eigen3::Eigen PROPERTIES INTERFACE_INCLUDE_DIRECTORIES ${DMCF_EIGEN_INCLUDE})
endif()
find_path(DMCF_NANOFLANN_INCLUDE nanoflann.hpp HINTS ${DMCF_DEPS_INCLUDE} REQUIRED)
find_package(Catch2 2 QUIET)
if(NOT TARGET Catch2::Catch2WithMain)
  find_path(DMCF_CATCH2_INCLUDE catch2/catch.hpp HINTS ${DMCF_DEPS_INCLUDE} REQUIRED)
  add_library(dmcf_catch_main STATIC catch_main.cpp)
  target_include_directories(dmcf_catch_main PUBLIC ${DMCF_CATCH2_INCLUDE})
  add_library(Catch2::Catch2WithMain ALIAS dmcf_catch_main)
endif()
message(STATUS "dmcf standalone: LibTorch ${Torch_VERSION}")

add_subdirectory(${DMCF_ROOT}/kernels ${CMAKE_BINARY_DIR}/kernels)
add_library(dmcf_test_support STATIC ${DMCF_ROOT}/tests/support/naive_ops.cpp)
target_include_directories(dmcf_test_support PUBLIC ${DMCF_ROOT}/tests)
target_link_libraries(dmcf_test_support PUBLIC ${TORCH_LIBRARIES})

add_executable(test_cuda_ops ${DMCF_ROOT}/tests/kernels/cuda/test_cuda_ops.cpp)
target_link_libraries(test_cuda_ops PRIVATE Catch2::Catch2WithMain dmcf_ops dmcf_test_support dmcf_warnings)
add_executable(bench_cuda_ops ${DMCF_ROOT}/benchmarks/cuda/bench_cuda_ops.cpp)
target_link_libraries(bench_cuda_ops PRIVATE dmcf_ops dmcf_test_support dmcf_warnings)
target_include_directories(bench_cuda_ops PRIVATE ${DMCF_ROOT}/benchmarks)
