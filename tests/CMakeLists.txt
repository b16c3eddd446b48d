# Catch2 tests through ctest, one folder per area; labels follow the Catch2 tags ([ops], [data], ...).
find_package(Catch2 2 REQUIRED)
include(Catch)

# dmcf_add_test(NAME LABEL l SOURCES... LIBS ...): a Catch2 executable whose test cases ctest discovers,
# labelled for `ctest -L` (ops, data, sph, train, eval, cli, configs, cuda, python).
function(dmcf_add_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE Catch2::Catch2WithMain dmcf_warnings ${T_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    DMCF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DMCF_EXTERNAL_DIR="${PROJECT_SOURCE_DIR}/tests/data/external"
    DMCF_OPS_LIBRARY="$<TARGET_FILE:dmcf_ops>")
  catch_discover_tests(${name} PROPERTIES LABELS "${T_LABEL}" ENVIRONMENT "OMP_NUM_THREADS=2")
endfunction()

foreach(dir support ops modules models formats sph metrics render export train eval cli configs demo cuda bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
