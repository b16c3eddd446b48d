# Rollouts and evaluation (`dmcf rollout`, `dmcf evaluate`): models rolled out on data splits into rollout.h5,
# scored with src/metrics, plotted with src/render.
add_library(dmcf_eval STATIC
  rollout.cpp
  evaluate.cpp
)
target_link_libraries(dmcf_eval
  PUBLIC dmcf_scene dmcf_model_file dmcf_core dmcf_data ${TORCH_LIBRARIES}
  PRIVATE dmcf_metrics dmcf_output dmcf_render dmcf_warnings)
