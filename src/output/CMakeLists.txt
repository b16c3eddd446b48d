# How every command writes its outputs (temporaries renamed into place, the --overwrite policy, interrupts,
# text files) and shows its progress. No torch here.
find_package(Threads REQUIRED)
# The fuzz targets (tests/data) compile these sources with clang, as dmcf_data's.
set(DMCF_OUTPUT_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/output.cpp ${CMAKE_CURRENT_SOURCE_DIR}/progress.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/text.cpp CACHE INTERNAL "the sources of dmcf_output")
add_library(dmcf_output STATIC ${DMCF_OUTPUT_SOURCES})
target_include_directories(dmcf_output PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(dmcf_output PUBLIC Threads::Threads PRIVATE dmcf_warnings)
