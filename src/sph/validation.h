// Measures of a simulation against the analytic cases of shared/reference/sph.md 3, shared by the [sph]
// tests and `bench_sph --validate`.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "sph/solver.h"

namespace dmcf::sph {

// The largest coordinate along `axis` of positions interleaved with dimension `dim`.
inline double max_coordinate(const std::vector<double>& x, int dim, int axis) {
  double m = -INFINITY;
  for (std::size_t i = std::size_t(axis); i < x.size(); i += std::size_t(dim)) m = std::max(m, x[i]);
  return m;
}

// L2 error of the fluid pressure relative to the hydrostatic profile rho0 |g| (H - y) of a 2D tank.
inline double hydrostatic_pressure_error(const Simulation& sim, double rho0, double g, double H) {
  const auto x = sim.positions();
  const auto p = sim.pressures();
  double num = 0, den = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double exact = rho0 * g * (H - x[2 * i + 1]);
    num += (p[i] - exact) * (p[i] - exact);
    den += exact * exact;
  }
  return std::sqrt(num / den);
}

}  // namespace dmcf::sph
