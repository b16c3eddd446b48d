# TorchScript export of DMCF models (`dmcf export`): the source generator and the module builder.
add_library(dmcf_export STATIC
  export.cpp
  dmcf_source.cpp
)
target_link_libraries(dmcf_export PUBLIC dmcf_model_file dmcf_core ${TORCH_LIBRARIES} PRIVATE dmcf_output dmcf_warnings)
