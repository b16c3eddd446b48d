# The models of src/models and the model configs.
dmcf_add_test(test_models LABEL train SOURCES test_dmcf.cpp LIBS dmcf_model_file dmcf_core dmcf_config dmcf_test_support)
target_compile_definitions(test_models PRIVATE DMCF_BINARY="$<TARGET_FILE:dmcf>")
add_dependencies(test_models dmcf)
dmcf_add_test(test_baselines LABEL train SOURCES test_baselines.cpp LIBS dmcf_model_file dmcf_core dmcf_config dmcf_test_support)
dmcf_add_test(test_ablations LABEL train SOURCES test_ablations.cpp LIBS dmcf_model_file dmcf_core dmcf_config dmcf_export dmcf_test_support)
