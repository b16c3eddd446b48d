# The models of src/models.
dmcf_add_test(test_models LABEL train SOURCES test_dmcf.cpp LIBS dmcf_core dmcf_test_support)
