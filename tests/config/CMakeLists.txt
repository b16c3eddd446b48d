# Every shipped config works as shipped: the model configs through `dmcf summary`, `init` and a model step; the
# generator configs of configs/data with every fixed scene in full and a few frames of each random recipe.
add_test(NAME model_configs
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_model_configs.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(model_configs PROPERTIES LABELS "configs" ENVIRONMENT "OMP_NUM_THREADS=1")

dmcf_add_test(test_data_configs LABEL configs SOURCES test_data_configs.cpp LIBS dmcf_sph)

# The reference configs' effective training settings against tables written from the reference's configs.
dmcf_add_test(test_config LABEL train SOURCES test_reference_recipes.cpp LIBS dmcf_config)
