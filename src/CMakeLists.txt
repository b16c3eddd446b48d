# The framework's models and the modules they are built of; the other folders add a library each, and src/cli
# the `dmcf` program.
add_library(dmcf_core STATIC
  modules/continuous_conv.cpp
  modules/neighbors.cpp
  models/layers.cpp
  models/dmcf.cpp
  models/cconv.cpp
  models/pointnet.cpp
  models/gns.cpp
  models/tf_checkpoint.cpp
  models/advection.cpp
  models/scripted_model.cpp
)
target_include_directories(dmcf_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dmcf_core PUBLIC dmcf_ops PRIVATE dmcf_data dmcf_warnings OpenMP::OpenMP_CXX)

foreach(dir output config runtime data model_file sph scene metrics render export train eval)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
add_subdirectory(cli)
