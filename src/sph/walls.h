// The solver's walls (internal to src/sph): the generalized wall boundary condition of Adami, Hu & Adams
// (2012), each wall particle's pressure, density and ghost velocity from the fluid around it.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>

#include "sph/equations.h"
#include "sph/kernel.h"
#include "sph/neighbour_grid.h"
#include "sph/particles.h"
#include "sph/solver.h"

namespace dmcf::sph {

// Adami 2012: the wall's pressure extrapolated from the fluid around it (hydrostatic correction with the
// wall's acceleration, 0 for static walls), its density by the inverse EOS, and the ghost velocity
// 2 v_wall - u~ (v_wall = 0) for the viscous terms.
template <int D>
void wall_state(Particles<D>& ps, const NeighbourGrid<D>& grid, const SolverParams& prm, const Kernel& kernel,
                std::size_t w, const std::array<double, D>& g, double support2) {
  double sw = 0, sp = 0, sv[D] = {}, sr[D] = {};
  const double* xw = &ps.x[w * D];
  grid.for_candidates(ps, w, false, [&](std::size_t f) {
    double r[D], r2 = 0;
    for (int k = 0; k < D; ++k) {
      r[k] = xw[k] - ps.x[f * D + k];
      r2 += r[k] * r[k];
    }
    if (r2 >= support2) return;
    const double W = kernel.w(std::sqrt(r2));
    sw += W;
    sp += ps.p[f] * W;
    for (int k = 0; k < D; ++k) {
      sv[k] += ps.v[f * D + k] * W;
      sr[k] += ps.rho[f] * r[k] * W;
    }
  });
  if (sw <= 0) {
    ps.p[w] = 0;
    ps.rho[w] = prm.rho0;
    ps.vol[w] = ps.mass / prm.rho0;
    for (int k = 0; k < D; ++k) ps.v[w * D + k] = 0;
    return;
  }
  double gr = 0;
  for (int k = 0; k < D; ++k) gr += g[k] * sr[k];
  ps.p[w] = (sp + gr) / sw;
  ps.rho[w] = eos::density(ps.p[w], prm);
  ps.vol[w] = ps.mass / ps.rho[w];
  for (int k = 0; k < D; ++k) ps.v[w * D + k] = -sv[k] / sw;
}

}  // namespace dmcf::sph
