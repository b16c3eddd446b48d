# The argument parser of every subcommand: a library of its own, so that tests/cli tests it alone. No torch.
add_library(dmcf_cli_args STATIC arguments.cpp)
target_include_directories(dmcf_cli_args PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(dmcf_cli_args PRIVATE dmcf_warnings)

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
  cmd_train.cpp
  cmd_rollout.cpp
  cmd_evaluate.cpp
  cmd_export.cpp
  cmd_render.cpp
  cmd_bench.cpp
  common_flags.cpp
)
target_link_libraries(dmcf PRIVATE dmcf_cli_args dmcf_model_file dmcf_core dmcf_config dmcf_data dmcf_sph dmcf_runtime dmcf_output dmcf_warnings)
# The libraries of the later areas, as they appear.
foreach(lib dmcf_metrics dmcf_render dmcf_export dmcf_train dmcf_eval)
  if(TARGET ${lib})
    target_link_libraries(dmcf PRIVATE ${lib})
  endif()
endforeach()
