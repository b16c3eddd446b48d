# LibTorch (cmake/DmcfTorch.cmake) and the rest, from Debian 12 packages (scripts/setup.sh installs them).
include(${CMAKE_CURRENT_LIST_DIR}/DmcfTorch.cmake)
# pip's libtorch.so exports a copy of libstdc++'s std::filesystem (64 functions), which binds before the
# system's libstdc++.so.6 (later in the programs' library order) and crashed std::filesystem::remove_all.
# libstdc++ first in every program's and library's order makes the system's copy the one used.
if(DMCF_TORCH_LIB_DIR)
  add_link_options("LINKER:--push-state,--no-as-needed" "-lstdc++" "LINKER:--pop-state")
endif()
find_package(OpenMP REQUIRED)
# One OpenMP runtime in a process: pip's torch carries its own libgomp.so.1, which the operators then use too.
if(DMCF_TORCH_LIB_DIR AND EXISTS "${DMCF_TORCH_LIB_DIR}/libgomp.so.1")
  set_property(TARGET OpenMP::OpenMP_CXX PROPERTY INTERFACE_LINK_LIBRARIES "${DMCF_TORCH_LIB_DIR}/libgomp.so.1")
endif()
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# Torch's CMake config appends its flags globally; keep only what its targets carry.
set(CMAKE_CXX_FLAGS "${CMAKE_CXX_FLAGS}")
message(STATUS "dmcf: LibTorch ${Torch_VERSION} (${Torch_DIR})")
