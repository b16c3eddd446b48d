# One `dmcf` program; each subcommand lives in its own file and is listed in commands.h.
add_executable(dmcf
  main.cpp
  cmd_version.cpp
)
target_link_libraries(dmcf PRIVATE dmcf_core dmcf_warnings)
if(TARGET dmcf_data)
  target_sources(dmcf PRIVATE cmd_inspect.cpp cmd_convert.cpp)
  target_link_libraries(dmcf PRIVATE dmcf_data)
  target_compile_definitions(dmcf PRIVATE DMCF_HAVE_DATA)
endif()
if(TARGET dmcf_sph)
  target_sources(dmcf PRIVATE cmd_generate.cpp)
  target_link_libraries(dmcf PRIVATE dmcf_sph)
  target_compile_definitions(dmcf PRIVATE DMCF_HAVE_SPH)
endif()
