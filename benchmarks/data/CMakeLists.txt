# bench_formats: GNS TFRecord reading throughput (CRC included) and peak memory while iterating.
add_executable(bench_formats bench_formats.cpp)
target_link_libraries(bench_formats PRIVATE dmcf_data dmcf_warnings)
