# The trainer: schedules, loss, pre-rollout, gradients through a training step, runs, resume, failures.
dmcf_add_test(test_trainer LABEL train SOURCES test_trainer.cpp LIBS dmcf_train dmcf_scene dmcf_model_file dmcf_core dmcf_config dmcf_data)
target_compile_definitions(test_trainer PRIVATE DMCF_BINARY="$<TARGET_FILE:dmcf>")
add_dependencies(test_trainer dmcf)
# Training data read on demand: partial reads, the frame cache, clips per format, prefetch, runs from disk.
dmcf_add_test(test_data_source LABEL train SOURCES test_data_source.cpp
              LIBS dmcf_train dmcf_scene dmcf_model_file dmcf_core dmcf_config dmcf_data)
target_compile_definitions(test_data_source PRIVATE DMCF_BINARY="$<TARGET_FILE:dmcf>")
add_dependencies(test_data_source dmcf)
# Data-parallel training over c10d's Gloo on loopback (only where dmcf_train has it: the gloo headers were found).
if(DMCF_GLOO_INCLUDE_DIR)
  dmcf_add_test(test_distributed LABEL train SOURCES test_distributed.cpp LIBS dmcf_train dmcf_model_file dmcf_core dmcf_config)
  target_compile_definitions(test_distributed PRIVATE DMCF_BINARY="$<TARGET_FILE:dmcf>")
  add_dependencies(test_distributed dmcf)
  # torchrun beside the Python whose torch is this LibTorch: the test starts dmcf's ranks with it too.
  get_filename_component(DMCF_PYTHON_BIN ${DMCF_PYTHON} DIRECTORY)
  # Debian's (1.13 on Python 3.11) fails to start any process: a one-process run tells.
  find_program(DMCF_TORCHRUN torchrun PATHS ${DMCF_PYTHON_BIN} NO_DEFAULT_PATH)
  if(DMCF_TORCHRUN)
    execute_process(COMMAND ${DMCF_TORCHRUN} --standalone --no_python --nproc_per_node 1 true
                    RESULT_VARIABLE DMCF_TORCHRUN_RC OUTPUT_QUIET ERROR_QUIET TIMEOUT 60)
  endif()
  if(DMCF_TORCHRUN AND DMCF_TORCHRUN_RC EQUAL 0)
    target_compile_definitions(test_distributed PRIVATE DMCF_TORCHRUN="${DMCF_TORCHRUN}")
  else()
    message(STATUS "dmcf: no working torchrun beside ${DMCF_PYTHON}: test_distributed starts its ranks with "
                   "scripts/launch.sh only")
  endif()
endif()
