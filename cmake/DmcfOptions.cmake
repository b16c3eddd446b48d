# Build options, warnings, compiler cache and the sanitizer build type.
option(DMCF_BUILD_TESTS "Build the test suite and the benchmarks" ON)
option(DMCF_NATIVE "Optimise for the building machine's CPU (-march=native)" ON)
# OFF: `dmcf render` writes GIF and PNG only, without FFmpeg's libraries (~140 shared libraries, ~170 MB), as
# the GPU check's bundle of programs (scripts/gpu_check.sh --prepare) is built.
option(DMCF_WITH_VIDEO "MP4 output of dmcf render (FFmpeg's libavcodec)" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CUDA_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# Warnings apply to our targets only (dmcf_warnings), not to third-party headers; host compiler flags stay off
# nvcc's command line (CUDA sources get theirs in cmake/DmcfCuda.cmake).
add_library(dmcf_warnings INTERFACE)
target_compile_options(dmcf_warnings INTERFACE "$<$<COMPILE_LANGUAGE:CXX>:-Wall;-Wextra;-Wno-unused-parameter>")
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 reports false positives inside its own AVX-512 intrinsics when Eigen's GEMM is inlined.
  target_compile_options(dmcf_warnings INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-Wno-maybe-uninitialized>)
endif()

if(DMCF_NATIVE)
  add_compile_options($<$<COMPILE_LANGUAGE:C,CXX>:-march=native>)
endif()

# CMAKE_BUILD_TYPE=Sanitize: AddressSanitizer + UndefinedBehaviorSanitizer, optimised enough to run the tests.
set(CMAKE_CXX_FLAGS_SANITIZE "-O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=undefined"
    CACHE STRING "Flags for the Sanitize build type" FORCE)
set(CMAKE_SHARED_LINKER_FLAGS_SANITIZE "-fsanitize=address,undefined" CACHE STRING "" FORCE)
set(CMAKE_EXE_LINKER_FLAGS_SANITIZE "-fsanitize=address,undefined" CACHE STRING "" FORCE)
