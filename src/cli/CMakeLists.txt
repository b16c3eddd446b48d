# One `dmcf` program; each subcommand lives in its own file and is listed in commands.h.
add_executable(dmcf
  main.cpp
  cmd_version.cpp
  cmd_inspect.cpp
  cmd_convert.cpp
  cmd_generate.cpp
  cmd_summary.cpp
  cmd_init.cpp
  cmd_import_tf.cpp
)
target_link_libraries(dmcf PRIVATE dmcf_core dmcf_config dmcf_data dmcf_sph dmcf_warnings)
