// The solver's equations (internal to src/sph): the Tait equation of state, the continuity equation, and the
// momentum equation with its pressure, viscous and artificial-viscosity pair terms.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>

#include "sph/kernel.h"
#include "sph/neighbour_grid.h"
#include "sph/particles.h"
#include "sph/solver.h"

namespace dmcf::sph {
namespace eos {

// tait_pressure and tait_density (solver.h), inline for the particle loops.
inline double pressure(double rho, const SolverParams& p) {
  const double p0 = p.rho0 * p.c0 * p.c0 / p.gamma, r = rho / p.rho0;
  // The common exponents without pow(), which costs as much as a particle's pair terms.
  const double r2 = r * r;
  const double rg = p.gamma == 7 ? r2 * r2 * r2 * r : p.gamma == 1 ? r : std::pow(r, p.gamma);
  return p0 * (rg - 1);
}

inline double density(double pressure, const SolverParams& p) {
  const double p0 = p.rho0 * p.c0 * p.c0 / p.gamma;
  // Below -p0 the EOS has no inverse; the floor keeps a wall that pulls hard finite (the diagnostics catch it).
  return p.rho0 * std::pow(std::max(pressure / p0 + 1, 1e-6), 1 / p.gamma);
}

// Elastic energy per unit mass, integral of p / rho^2 from rho0 to rho (0 at rest density).
inline double elastic_energy(double rho, const SolverParams& p) {
  const double p0 = p.rho0 * p.c0 * p.c0 / p.gamma;
  if (p.gamma == 1) return p0 * (std::log(rho / p.rho0) / p.rho0 + 1 / rho - 1 / p.rho0);
  const double g1 = p.gamma - 1;
  return p0 * ((std::pow(rho / p.rho0, g1) - 1) / (g1 * p.rho0) + 1 / rho - 1 / p.rho0);
}

}  // namespace eos

// Continuity: d rho_i / dt = rho_i sum_j V_j (v_i - v_j) . grad_i W_ij, walls with their own velocity (0)
// and the volume of their last extrapolated density.
template <int D>
double density_rate(const Particles<D>& ps, const NeighbourLists<D>& nb, std::size_t i) {
  const double* xi = &ps.x[i * D];
  const double* vi = &ps.v[i * D];
  double div = 0;
  for (std::size_t n = 0; n < nb.nb_count[i]; ++n) {
    const std::size_t j = nb.nb_j[i * nb.cap + n];
    double vg = 0;
    for (int k = 0; k < D; ++k) vg += (j >= ps.nf ? vi[k] : vi[k] - ps.v[j * D + k]) * (xi[k] - ps.x[j * D + k]);
    div += ps.vol[j] * nb.nb_fw[i * nb.cap + n] * vg;
  }
  return ps.rho[i] * div;
}

// Momentum (Adami 2012): pressure and viscous pair terms weighted by V_i^2 + V_j^2, plus artificial viscosity,
// each pair term the exact negation of its (j, i) counterpart.
template <int D>
void momentum_rate(Particles<D>& ps, const NeighbourLists<D>& nb, const SolverParams& prm, const Kernel& kernel,
                   std::size_t i, const std::array<double, D>& g) {
  const double* xi = &ps.x[i * D];
  const double* vi = &ps.v[i * D];
  const double rhoi = ps.rho[i], pi = ps.p[i], Vi = ps.vol[i];
  const double h = kernel.h();
  const double eta = prm.nu * prm.rho0;
  const double av = ps.mass * ps.mass * prm.alpha * h * prm.c0;
  double force[D] = {};
  for (std::size_t n = 0; n < nb.nb_count[i]; ++n) {
    const std::size_t j = nb.nb_j[i * nb.cap + n];
    const double fw = nb.nb_fw[i * nb.cap + n];
    double r[D], r2 = 0;
    for (int k = 0; k < D; ++k) {
      r[k] = xi[k] - ps.x[j * D + k];
      r2 += r[k] * r[k];
    }
    const double rhoj = ps.rho[j], pj = ps.p[j], Vj = ps.vol[j];
    // For a wall, v_j is its ghost velocity.
    double vij[D], vr = 0;
    for (int k = 0; k < D; ++k) {
      vij[k] = vi[k] - ps.v[j * D + k];
      vr += vij[k] * r[k];
    }
    const double pt = (rhoj * pi + rhoi * pj) / (rhoi + rhoj);
    const double vv = Vi * Vi + Vj * Vj;
    const double press = -vv * pt * fw;
    const double visc = vv * eta * fw;
    const double art = vr < 0 ? av * vr / (0.5 * (rhoi + rhoj) * (r2 + 0.01 * h * h)) * fw : 0.0;
    for (int k = 0; k < D; ++k) force[k] += (press + art) * r[k] + visc * vij[k];
  }
  for (int k = 0; k < D; ++k) ps.a[i * D + k] = force[k] / ps.mass + g[k];
}

}  // namespace dmcf::sph
