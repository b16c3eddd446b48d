# The argument parser that every `dmcf` subcommand uses (src/cli/arguments.h), on its own.
dmcf_add_test(test_cli_args LABEL cli SOURCES test_arguments.cpp LIBS dmcf_cli_args)
