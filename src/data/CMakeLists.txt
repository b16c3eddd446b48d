# Data sets: the trajectory model and the GNS (TFRecord), DMCF (msgpack.zst) and HDF5 formats; rollout files.
# No torch here.
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json 3 REQUIRED)
find_package(ZLIB REQUIRED)
find_library(ZSTD_LIBRARY zstd REQUIRED)

# The fuzz targets (tests/data) compile these same sources with clang.
set(DMCF_DATA_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/crc32c.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/tfrecord.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/protobuf.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/trajectory.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/gns.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/dmcf_msgpack.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/fluid_view.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/hdf5_handle.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/hdf5_format.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/rollout_file.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/dataset.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/boundary.cpp
  CACHE INTERNAL "the sources of dmcf_data")

add_library(dmcf_data STATIC ${DMCF_DATA_SOURCES})
target_include_directories(dmcf_data PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_include_directories(dmcf_data SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(dmcf_data
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE dmcf_output dmcf_warnings ${HDF5_C_LIBRARIES} ZLIB::ZLIB ${ZSTD_LIBRARY})
# msgpack-c is used header-only and without Boost.
target_compile_definitions(dmcf_data PRIVATE MSGPACK_NO_BOOST)
