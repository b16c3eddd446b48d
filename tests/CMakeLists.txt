# Catch2 tests through ctest, one folder per area; labels follow the Catch2 tags ([ops], [data], ...).
find_package(Catch2 2 REQUIRED)
include(Catch)

# dmcf_add_test(NAME LABEL l [SKIP_REGEX r] SOURCES... LIBS ...): a Catch2 executable whose test cases ctest
# discovers, labelled for `ctest -L` (ops, data, sph, train, eval, cli, configs, cuda, python, structure). A
# filter that matches no test case fails (-w NoTests); a test whose output matches SKIP_REGEX counts as skipped.
function(dmcf_add_test name)
  cmake_parse_arguments(T "" "LABEL;SKIP_REGEX" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE Catch2::Catch2WithMain dmcf_warnings ${T_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    DMCF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DMCF_EXTERNAL_DIR="${PROJECT_SOURCE_DIR}/tests/data/external"
    DMCF_OPS_LIBRARY="$<TARGET_FILE:dmcf_ops>")
  set(properties LABELS "${T_LABEL}" ENVIRONMENT "OMP_NUM_THREADS=2")
  if(T_SKIP_REGEX)
    list(APPEND properties SKIP_REGULAR_EXPRESSION "${T_SKIP_REGEX}")
  endif()
  catch_discover_tests(${name} EXTRA_ARGS -w NoTests PROPERTIES ${properties})
endfunction()

# render and demo write MP4s: a build without them (DMCF_WITH_VIDEO=OFF, the GPU check's bundle) leaves them out.
foreach(dir support structure output runtime kernels modules models data scene sph metrics render export train eval cli config demo)
  if(NOT DMCF_WITH_VIDEO AND (dir STREQUAL "render" OR dir STREQUAL "demo"))
    continue()
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
