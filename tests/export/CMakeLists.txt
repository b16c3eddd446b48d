# dmcf export: exported TorchScript steps against the native step, in-process, from a program
# that links only LibTorch and the operators, and from Python.

# The minimal user of an exported file: LibTorch and libdmcf_ops.so only (dmcf_ops carries --no-as-needed).
add_executable(load_torchscript load_torchscript.cpp)
target_link_libraries(load_torchscript PRIVATE dmcf_ops dmcf_warnings)

# Writes the cases (model, export, inputs, native result) that test_export.py reads.
add_executable(export_case export_case.cpp export_cases.cpp)
target_link_libraries(export_case PRIVATE dmcf_export dmcf_model_file dmcf_core dmcf_config dmcf_warnings)
target_compile_definitions(export_case PRIVATE DMCF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

dmcf_add_test(test_export LABEL eval SOURCES test_export.cpp export_cases.cpp LIBS dmcf_export dmcf_model_file dmcf_core dmcf_config)
target_compile_definitions(test_export PRIVATE
  DMCF_BINARY="$<TARGET_FILE:dmcf>"
  LOAD_TORCHSCRIPT="$<TARGET_FILE:load_torchscript>")
add_dependencies(test_export dmcf load_torchscript)

# DMCF_PYTHON: the interpreter whose torch is the LibTorch built against (cmake/DmcfDependencies.cmake).
add_test(NAME python_export
  COMMAND ${DMCF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_export.py $<TARGET_FILE:dmcf_ops> $<TARGET_FILE:export_case>)
set_tests_properties(python_export PROPERTIES LABELS "eval;python" ENVIRONMENT "OMP_NUM_THREADS=2")
