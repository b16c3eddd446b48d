// The solver's diagnostics and output (internal to src/sph): the state of a frame (Diagnostics), the fluid
// fields and frames in the particles' initial order.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "sph/equations.h"
#include "sph/geometry.h"
#include "sph/integrator.h"
#include "sph/kernel.h"
#include "sph/particles.h"
#include "sph/solver.h"

namespace dmcf::sph {

template <int D>
Diagnostics diagnostics(const Particles<D>& ps, const Integrator<D>& integrator, const SolverParams& prm,
                        const Kernel& kernel, const SolidMap& solids) {
  const std::array<double, D>& g_full = integrator.full_gravity();
  Diagnostics d;
  d.time = integrator.time();
  d.substeps = integrator.substeps();
  d.step_limit = integrator.step_limited();
  d.cfl_speed = 0.25 * kernel.h() / integrator.last_dt() - prm.c0;
  double err_sum = 0, energy = 0;
  for (std::size_t i = 0; i < ps.nf; ++i) {
    const double* x = &ps.x[i * D];
    const double* v = &ps.v[i * D];
    double v2 = 0, gx = 0;
    for (int k = 0; k < D; ++k) {
      d.finite = d.finite && std::isfinite(x[k]) && std::isfinite(v[k]);
      v2 += v[k] * v[k];
      gx += g_full[k] * x[k];
    }
    d.finite = d.finite && std::isfinite(ps.rho[i]);
    const double err = std::abs(ps.rho[i] / prm.rho0 - 1);
    d.max_density_error = std::max(d.max_density_error, err);
    err_sum += err;
    d.max_speed = std::max(d.max_speed, std::sqrt(v2));
    energy += ps.mass * (0.5 * v2 - gx + eos::elastic_energy(ps.rho[i], prm));
    if (solids.depth(x) > prm.dx) ++d.in_solid;
    if (solids.outside(x)) ++d.outside;
  }
  d.mean_density_error = ps.nf ? err_sum / double(ps.nf) : 0;
  d.energy = energy;
  return d;
}

// 0 positions, 1 velocities, 2 densities, 3 pressures of the fluid, by initial index.
template <int D>
std::vector<double> by_id(const Particles<D>& ps, const SolverParams& prm, int what) {
  const std::size_t w = what < 2 ? D : 1;
  std::vector<double> out(ps.nf * w);
  for (std::size_t i = 0; i < ps.nf; ++i)
    for (std::size_t k = 0; k < w; ++k) {
      const double value = what == 0   ? ps.x[i * D + k]
                           : what == 1 ? ps.v[i * D + k]
                           : what == 2 ? ps.rho[i]
                                       : eos::pressure(ps.rho[i], prm);
      out[ps.id[i] * w + k] = value;
    }
  return out;
}

// Positions and velocities as float32 [n, dim] by initial index.
template <int D>
void write_frame(const Particles<D>& ps, float* position, float* velocity) {
  for (std::size_t i = 0; i < ps.nf; ++i)
    for (int k = 0; k < D; ++k) {
      position[ps.id[i] * D + k] = float(ps.x[i * D + k]);
      velocity[ps.id[i] * D + k] = float(ps.v[i * D + k]);
    }
}

}  // namespace dmcf::sph
