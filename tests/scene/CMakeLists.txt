# Training scenes from data sets: fractions of a split, the frame cache, clips read on demand for every format.
dmcf_add_test(test_scene LABEL train SOURCES test_source.cpp LIBS dmcf_scene dmcf_data)
target_compile_definitions(test_scene PRIVATE DMCF_BINARY="$<TARGET_FILE:dmcf>")
add_dependencies(test_scene dmcf)
