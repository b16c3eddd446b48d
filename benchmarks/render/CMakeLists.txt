# bench_render: ms per rendered frame.
find_package(HDF5 REQUIRED COMPONENTS C)
add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE dmcf_render dmcf_warnings ${HDF5_C_LIBRARIES})
target_include_directories(bench_render SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
