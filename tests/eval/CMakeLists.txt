# dmcf rollout / dmcf evaluate: in-process rollouts and metrics, and the commands end to end.
find_package(HDF5 REQUIRED COMPONENTS C)
dmcf_add_test(test_eval LABEL eval SOURCES test_eval.cpp
  LIBS dmcf_eval dmcf_export dmcf_render dmcf_model_file dmcf_core dmcf_config dmcf_data ${HDF5_C_LIBRARIES})
target_include_directories(test_eval SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(test_eval PRIVATE DMCF_BINARY="$<TARGET_FILE:dmcf>")
add_dependencies(test_eval dmcf)
