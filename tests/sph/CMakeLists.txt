# The SPH solver against physics (hydrostatics, dam break, momentum), determinism, configs and the generator.
dmcf_add_test(test_sph LABEL sph
  SOURCES test_kernel_geometry.cpp test_physics.cpp test_config_generate.cpp
  LIBS dmcf_sph OpenMP::OpenMP_CXX)
