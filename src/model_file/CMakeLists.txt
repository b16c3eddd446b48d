# Model files (`--model M`): the model a config names, saved and loaded with its config; above both the models
# and the config, so that neither depends on the other.
add_library(dmcf_model_file STATIC model_file.cpp)
target_link_libraries(dmcf_model_file PUBLIC dmcf_core dmcf_config PRIVATE dmcf_output dmcf_warnings)
