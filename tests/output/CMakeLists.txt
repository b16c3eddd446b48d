# src/output (how every command writes its outputs) on its own.
dmcf_add_test(test_output LABEL cli SOURCES test_output.cpp LIBS dmcf_output)
