# bench_model: ms per step of the DMCF model at WaterRamps and WBC-SPH sizes (randomly initialised weights).
add_executable(bench_model bench_model.cpp)
target_link_libraries(bench_model PRIVATE dmcf_scene dmcf_core dmcf_config dmcf_warnings)
target_include_directories(bench_model PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(bench_model PRIVATE DMCF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
