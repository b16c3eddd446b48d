# The tree's shape: src/ folders include only lower layers, and no source file of src/ or kernels/ is over 700
# lines (check_layers.py holds the layers). The test that the check can fail runs it on a tree with a violation.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME structure_layers COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py ${PROJECT_SOURCE_DIR})
add_test(NAME structure_layers_catch
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_check_layers.sh ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py)
set_tests_properties(structure_layers structure_layers_catch PROPERTIES LABELS "structure")
