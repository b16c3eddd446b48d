# The argument parser that every `dmcf` subcommand uses (src/cli/arguments.h), on its own.
dmcf_add_test(test_cli_args LABEL cli SOURCES test_arguments.cpp LIBS dmcf_cli_args)

# `dmcf bench` through the built program (tiny scenes).
add_test(NAME dmcf_bench COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_bench.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(dmcf_bench PROPERTIES LABELS "eval" TIMEOUT 300 ENVIRONMENT "OMP_NUM_THREADS=1")
