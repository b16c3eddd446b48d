# libdmcf_ops.so: the only library that registers operators (schema in ops.cpp).
add_library(dmcf_ops SHARED
  ops.cpp
  checks.cpp
  cpu/cconv.cpp
  cpu/ascc.cpp
  cpu/radius_search.cpp
  cpu/query_points.cpp
  autograd/cconv.cpp
  autograd/ascc.cpp
)
target_include_directories(dmcf_ops
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dmcf_ops PUBLIC ${TORCH_LIBRARIES} PRIVATE OpenMP::OpenMP_CXX Eigen3::Eigen dmcf_warnings)
target_compile_definitions(dmcf_ops PRIVATE EIGEN_DONT_PARALLELIZE)
# sqrt without errno lets the corner mapping vectorise; nothing here reads errno.
target_compile_options(dmcf_ops PRIVATE -fno-math-errno)
# Programs that only load TorchScript files still need the registrations: keep the library linked.
target_link_options(dmcf_ops INTERFACE "LINKER:--no-as-needed")
set_target_properties(dmcf_ops PROPERTIES CXX_VISIBILITY_PRESET default)
