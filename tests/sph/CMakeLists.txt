# The SPH solver against physics (hydrostatics, dam break, momentum), determinism, configs and the generator.
dmcf_add_test(test_sph LABEL sph
  SOURCES test_kernel_geometry.cpp test_physics.cpp test_config_generate.cpp
  LIBS dmcf_sph OpenMP::OpenMP_CXX)
# The `dmcf generate` tests run the program itself.
target_sources(test_sph PRIVATE test_cli_generate.cpp)
target_compile_definitions(test_sph PRIVATE DMCF_BINARY="$<TARGET_FILE:dmcf>")
add_dependencies(test_sph dmcf)
