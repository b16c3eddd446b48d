# bench_export [--threads N] [--steps S]: ms per step, the exported TorchScript module against the native step.
add_executable(bench_export bench_export.cpp)
target_link_libraries(bench_export PRIVATE dmcf_export dmcf_model_file dmcf_core dmcf_config dmcf_warnings)
target_compile_definitions(bench_export PRIVATE DMCF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
