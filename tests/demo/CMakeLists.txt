# The one-command demo (scripts/demo.sh) at a tiny size: every stage runs and writes what the README promises.
add_test(NAME demo_tiny COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_demo.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(demo_tiny PROPERTIES LABELS "eval" TIMEOUT 900 ENVIRONMENT "OMP_NUM_THREADS=2")
