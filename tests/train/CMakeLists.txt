# The trainer: schedules, loss, pre-rollout, gradients through a training step, runs, resume, failures.
dmcf_add_test(test_trainer LABEL train SOURCES test_trainer.cpp LIBS dmcf_train dmcf_scene dmcf_core dmcf_config dmcf_data)
target_compile_definitions(test_trainer PRIVATE DMCF_BINARY="$<TARGET_FILE:dmcf>")
add_dependencies(test_trainer dmcf)
