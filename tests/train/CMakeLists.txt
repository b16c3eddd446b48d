# The trainer: schedules, loss, pre-rollout, gradients through a training step, runs, resume, failures.
dmcf_add_test(test_trainer LABEL train SOURCES test_trainer.cpp LIBS dmcf_train dmcf_scene dmcf_core dmcf_config dmcf_data)
target_compile_definitions(test_trainer PRIVATE DMCF_BINARY="$<TARGET_FILE:dmcf>")
add_dependencies(test_trainer dmcf)
# Data-parallel training over c10d's Gloo on loopback (only where dmcf_train has it: the gloo headers were found).
if(DMCF_GLOO_INCLUDE_DIR)
  dmcf_add_test(test_distributed LABEL train SOURCES test_distributed.cpp LIBS dmcf_train dmcf_core dmcf_config)
  target_compile_definitions(test_distributed PRIVATE DMCF_BINARY="$<TARGET_FILE:dmcf>")
  add_dependencies(test_distributed dmcf)
endif()
