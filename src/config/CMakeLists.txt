# Typed YAML config reading shared by every config format (data recipes, models, training). No torch here.
find_package(yaml-cpp REQUIRED)
add_library(dmcf_config STATIC yaml_reader.cpp model_config.cpp config.cpp)
target_include_directories(dmcf_config PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(dmcf_config PUBLIC yaml-cpp PRIVATE dmcf_warnings)
