# All dependencies come from Debian 12 packages (scripts/setup.sh installs them).
find_package(Torch REQUIRED)
find_package(OpenMP REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# Torch's CMake config appends its flags globally; keep only what its targets carry.
set(CMAKE_CXX_FLAGS "${CMAKE_CXX_FLAGS}")
message(STATUS "dmcf: LibTorch ${Torch_VERSION}")
