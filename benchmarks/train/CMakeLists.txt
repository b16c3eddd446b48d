# bench_train: training iterations per second (batch 2, window 5) at WaterRamps and WBC-SPH sizes.
add_executable(bench_train bench_train.cpp)
target_link_libraries(bench_train PRIVATE dmcf_train dmcf_scene dmcf_model_file dmcf_core dmcf_config dmcf_runtime dmcf_warnings)
target_compile_definitions(bench_train PRIVATE DMCF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# bench_synthetic_data: the synthetic data sets of bench_data.sh (training from disk within a memory budget).
find_package(HDF5 REQUIRED COMPONENTS C)
add_executable(bench_synthetic_data synthetic_data.cpp)
target_include_directories(bench_synthetic_data SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(bench_synthetic_data PRIVATE dmcf_data dmcf_warnings ${HDF5_C_LIBRARIES})
