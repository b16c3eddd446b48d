# bench_sph: milliseconds per output frame (2.5 ms simulated) of the WCSPH solver, particle-substeps per second
# and the scaling with the particle count; --validate checks the physics on the scenes of configs/data.
add_executable(bench_sph bench_sph.cpp)
target_link_libraries(bench_sph PRIVATE dmcf_sph dmcf_warnings OpenMP::OpenMP_CXX)
target_compile_definitions(bench_sph PRIVATE DMCF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
