# The trainer behind `dmcf train`.
add_library(dmcf_train STATIC trainer.cpp)
target_link_libraries(dmcf_train PUBLIC dmcf_scene dmcf_core dmcf_config dmcf_data PRIVATE dmcf_warnings)
