# Evaluation metrics (dmcf.md 4, formats.md 3): plain C++ over float arrays, no torch, so the library builds
# in seconds and can be used by any tool.
add_library(dmcf_metrics STATIC
  metrics.cpp
  emd.cpp
  sinkhorn.cpp
)
target_include_directories(dmcf_metrics PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(dmcf_metrics PRIVATE dmcf_warnings OpenMP::OpenMP_CXX)
