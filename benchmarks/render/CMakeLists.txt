# bench_render: ms per rendered frame, of a rollout file written by dmcf's own writer.
add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE dmcf_render dmcf_data dmcf_warnings)
