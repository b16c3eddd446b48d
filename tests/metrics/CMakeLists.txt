# The evaluation metrics against hand-computed cases and brute force; `test_metrics "[.bench]"` prints the
# timings and the EMD approximation error quoted in src/metrics/metrics.h.
dmcf_add_test(test_metrics LABEL eval
  SOURCES test_metrics.cpp
  LIBS dmcf_metrics)
