# Data-set formats: the real external samples, round trips, bad input, and (with clang) a fuzz target.
find_package(HDF5 REQUIRED COMPONENTS C)
find_library(ZSTD_LIBRARY zstd REQUIRED)

dmcf_add_test(test_formats LABEL data
  SOURCES test_crc_tfrecord.cpp test_gns.cpp test_dmcf.cpp test_hdf5.cpp test_bad_input.cpp
  LIBS dmcf_data ${HDF5_C_LIBRARIES} ${ZSTD_LIBRARY})
# msgpack-c is used header-only and without Boost, as in src/data.
target_compile_definitions(test_formats PRIVATE MSGPACK_NO_BOOST)
target_include_directories(test_formats SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})

# The commands as a user runs them; a separate program because it needs the whole `dmcf` build.
dmcf_add_test(test_formats_cli LABEL data SOURCES test_cli.cpp LIBS dmcf_data)
target_compile_definitions(test_formats_cli PRIVATE DMCF_BINARY="$<TARGET_FILE:dmcf>")
add_dependencies(test_formats_cli dmcf)
