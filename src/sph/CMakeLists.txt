# The SPH data generator: solver, scenes, YAML configs and the data-set driver. No torch here (fast builds).
# solver.cpp composes the solver's header-only pieces, so that its particle loops stay inlined: particles.h,
# neighbour_grid.h, equations.h, walls.h, integrator.h, diagnostics.h.
add_library(dmcf_sph STATIC
  kernel.cpp
  geometry.cpp
  solver.cpp
  config.cpp
  generate.cpp
)
target_include_directories(dmcf_sph PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(dmcf_sph PUBLIC dmcf_data PRIVATE dmcf_config dmcf_output dmcf_warnings OpenMP::OpenMP_CXX)
# Pair terms must round identically for (i, j) and (j, i): no fused multiply-adds, whose pairing of products
# would differ between the two.
target_compile_options(dmcf_sph PRIVATE -ffp-contract=off)
