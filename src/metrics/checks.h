// Input checks shared by the metrics: each throws std::invalid_argument "dmcf::metrics::<metric>: ...".
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include "metrics/metrics.h"

namespace dmcf::metrics::detail {

[[noreturn]] inline void fail(const char* metric, const std::string& what) {
  throw std::invalid_argument(std::string("dmcf::metrics::") + metric + ": " + what);
}

// A point set `name`: dim 2 or 3, data present, finite values; empty only when allowed.
inline void check_points(const char* metric, const char* name, Points p, bool allow_empty = false) {
  if (p.dim != 2 && p.dim != 3)
    fail(metric, std::string(name) + " must have dim 2 or 3, got " + std::to_string(p.dim));
  if (p.n < 0 || (p.n == 0 && !allow_empty))
    fail(metric, std::string(name) + " must have at least one point, got n = " + std::to_string(p.n));
  if (p.n > 0 && p.data == nullptr) fail(metric, std::string(name) + " has n = " + std::to_string(p.n) + " but no data");
  for (int64_t k = 0; k < p.n * p.dim; ++k)
    if (!std::isfinite(p.data[k]))
      fail(metric, std::string(name) + " has a non-finite value (NaN/Inf) at point " + std::to_string(k / p.dim) +
                       ", axis " + std::to_string(k % p.dim));
}

// Two point sets with the same dim (and the same n when `same_n`).
inline void check_pair(const char* metric, Points pred, Points gt, bool same_n) {
  check_points(metric, "pred", pred);
  check_points(metric, "gt", gt);
  if (pred.dim != gt.dim)
    fail(metric, "pred and gt must have the same dim, got " + std::to_string(pred.dim) + " and " + std::to_string(gt.dim));
  if (same_n && pred.n != gt.n)
    fail(metric, "pred and gt must have the same number of points, got " + std::to_string(pred.n) + " and " +
                     std::to_string(gt.n));
}

inline void check_positive(const char* metric, const char* name, double v) {
  if (!(std::isfinite(v) && v > 0)) fail(metric, std::string(name) + " must be positive and finite, got " + std::to_string(v));
}

}  // namespace dmcf::metrics::detail
