// Catch2's main for tests/kernels/cuda/standalone where the system has no Catch2 (the header comes from
// DMCF_DEPS_INCLUDE).
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>
