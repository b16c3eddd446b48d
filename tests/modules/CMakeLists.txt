# The torch modules of src/modules against the operators and the naive reference.
dmcf_add_test(test_modules LABEL ops SOURCES test_modules.cpp LIBS dmcf_core dmcf_test_support)
