# Data-set trajectories as model inputs (tensors), shared by the trainer, the rollout and the benchmarks.
add_library(dmcf_scene STATIC scene.cpp source.cpp)
target_link_libraries(dmcf_scene PUBLIC dmcf_core dmcf_data PRIVATE dmcf_warnings)
