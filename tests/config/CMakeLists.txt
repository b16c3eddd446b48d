# The shipped configs' effective settings against tables written from the references.
dmcf_add_test(test_config LABEL train SOURCES test_reference_recipes.cpp LIBS dmcf_config)
