# Data-set formats: the real external samples, round trips, bad input, and (with clang) a fuzz target.
find_package(HDF5 REQUIRED COMPONENTS C)
find_library(ZSTD_LIBRARY zstd REQUIRED)

dmcf_add_test(test_formats LABEL data
  SOURCES test_crc_tfrecord.cpp test_gns.cpp test_dmcf.cpp test_hdf5.cpp test_bad_input.cpp test_boundary.cpp
          test_round_trip.cpp
  LIBS dmcf_data ${HDF5_C_LIBRARIES} ${ZSTD_LIBRARY})
# msgpack-c is used header-only and without Boost, as in src/data.
target_compile_definitions(test_formats PRIVATE MSGPACK_NO_BOOST)
target_include_directories(test_formats SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})

# The commands as a user runs them; a separate program because it needs the whole `dmcf` build.
dmcf_add_test(test_formats_cli LABEL data SOURCES test_cli.cpp LIBS dmcf_data)
target_compile_definitions(test_formats_cli PRIVATE DMCF_BINARY="$<TARGET_FILE:dmcf>")
add_dependencies(test_formats_cli dmcf)

# Fuzz targets (libFuzzer) for the TFRecord/protobuf and the msgpack parsers. They need clang's
# -fsanitize=fuzzer, so they are built with clang++ outside the project's compiler, only where it links, and each
# runs for a bounded time as a ctest test (a crash, leak, sanitizer report or hang fails it).
find_program(DMCF_FUZZ_CXX NAMES clang++ clang++-14)
set(fuzz_ok 1)
if(DMCF_FUZZ_CXX)
  set(probe ${CMAKE_CURRENT_BINARY_DIR}/fuzz_probe.cpp)
  file(WRITE ${probe} "#include <cstddef>\n#include <cstdint>\n"
       "extern \"C\" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }\n")
  execute_process(COMMAND ${DMCF_FUZZ_CXX} -fsanitize=fuzzer,address,undefined ${probe}
                  -o ${CMAKE_CURRENT_BINARY_DIR}/fuzz_probe RESULT_VARIABLE fuzz_ok OUTPUT_QUIET ERROR_QUIET)
endif()
if(DMCF_FUZZ_CXX AND fuzz_ok EQUAL 0)
  message(STATUS "dmcf: fuzz targets with ${DMCF_FUZZ_CXX}")
  set(fuzz_flags -std=c++17 -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=undefined
      -DMSGPACK_NO_BOOST -I${PROJECT_SOURCE_DIR}/src)
  foreach(inc ${HDF5_INCLUDE_DIRS})
    list(APPEND fuzz_flags -isystem ${inc})
  endforeach()
  file(GLOB data_headers ${PROJECT_SOURCE_DIR}/src/data/*.h)
  set(fuzz_objects)
  foreach(src ${DMCF_DATA_SOURCES} ${DMCF_OUTPUT_SOURCES})
    get_filename_component(stem ${src} NAME_WE)
    set(obj ${CMAKE_CURRENT_BINARY_DIR}/fuzz_objects/${stem}.o)
    add_custom_command(OUTPUT ${obj}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/fuzz_objects
      COMMAND ${DMCF_FUZZ_CXX} ${fuzz_flags} -fsanitize=fuzzer-no-link -c ${src} -o ${obj}
      DEPENDS ${src} ${data_headers} COMMENT "clang++ (fuzz) ${stem}.cpp" VERBATIM)
    list(APPEND fuzz_objects ${obj})
  endforeach()
  set(fuzz_programs)
  foreach(parser tfrecord msgpack)
    set(program ${CMAKE_BINARY_DIR}/bin/fuzz_${parser})
    add_custom_command(OUTPUT ${program}
      COMMAND ${DMCF_FUZZ_CXX} ${fuzz_flags} -fsanitize=fuzzer ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${parser}.cpp
              ${fuzz_objects} -o ${program} ${HDF5_C_LIBRARIES} ${ZSTD_LIBRARY} -lz
      DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${parser}.cpp ${fuzz_objects} COMMENT "fuzz_${parser}" VERBATIM)
    list(APPEND fuzz_programs ${program})
    # libFuzzer adds what it finds to the first directory (in the build tree) and only reads the seeds.
    set(corpus ${CMAKE_CURRENT_BINARY_DIR}/fuzz_corpus_${parser})
    file(MAKE_DIRECTORY ${corpus})
    add_test(NAME fuzz_${parser}
      COMMAND ${program} -max_total_time=20 -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
              -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/fuzz_crash_${parser}-
              ${corpus} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_seeds/${parser})
    set_tests_properties(fuzz_${parser} PROPERTIES LABELS data TIMEOUT 120)
  endforeach()
  add_custom_target(fuzz_formats DEPENDS ${fuzz_programs})
  add_dependencies(test_formats fuzz_formats)
else()
  message(STATUS "dmcf: no clang++ with -fsanitize=fuzzer; the fuzz targets are not built")
endif()
