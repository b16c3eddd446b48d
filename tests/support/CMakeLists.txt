# Test support: the naive LibTorch reference of the dmcf operators (also the benchmark's naive baseline).
add_library(dmcf_test_support STATIC naive_ops.cpp)
target_include_directories(dmcf_test_support PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(dmcf_test_support PUBLIC ${TORCH_LIBRARIES} PRIVATE dmcf_warnings)
