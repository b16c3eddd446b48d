# Process-wide compute settings (threads, BLAS, allocator, the operators' product precision, the device) shared by the dmcf program and the benchmarks.
add_library(dmcf_runtime STATIC compute.cpp device.cpp)
target_include_directories(dmcf_runtime PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(dmcf_runtime PRIVATE dmcf_ops ${TORCH_LIBRARIES} ${CMAKE_DL_LIBS} dmcf_warnings)
