# The framework: modules, models, data, SPH, training, evaluation, export and the `dmcf` program.
add_library(dmcf_core STATIC
  modules/continuous_conv.cpp
  modules/neighbors.cpp
  models/layers.cpp
  models/dmcf.cpp
  models/cconv.cpp
  models/pointnet.cpp
  models/gns.cpp
  models/tf_checkpoint.cpp
  models/model_file.cpp
)
target_include_directories(dmcf_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dmcf_core PUBLIC dmcf_ops dmcf_config PRIVATE dmcf_data dmcf_output dmcf_warnings OpenMP::OpenMP_CXX)

foreach(dir output config runtime data sph scene metrics render export train eval)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
add_subdirectory(cli)
