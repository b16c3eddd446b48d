# The argument parser that every `dmcf` subcommand uses (src/cli/arguments.h), on its own.
dmcf_add_test(test_cli_args LABEL cli SOURCES test_arguments.cpp LIBS dmcf_cli_args)

# `dmcf bench` through the built program (tiny scenes).
add_test(NAME dmcf_bench COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_bench.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(dmcf_bench PROPERTIES LABELS "eval" TIMEOUT 300 ENVIRONMENT "OMP_NUM_THREADS=1")

# The published Liquid3d model on the published canyon scene (tests/data/external), end to end.
add_test(NAME published_model COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_published_model.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(published_model PROPERTIES LABELS "eval" TIMEOUT 600 ENVIRONMENT "OMP_NUM_THREADS=2")

# Every command that writes follows one output policy (--overwrite, temporaries, interrupts); every
# subcommand reports bad input in one line.
add_test(NAME outputs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_outputs.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(outputs PROPERTIES LABELS "cli" TIMEOUT 600 ENVIRONMENT "OMP_NUM_THREADS=2")
add_test(NAME bad_input COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_bad_input.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(bad_input PROPERTIES LABELS "cli" TIMEOUT 300 ENVIRONMENT "OMP_NUM_THREADS=2")
