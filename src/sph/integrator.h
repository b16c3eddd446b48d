// The solver's time stepping (internal to src/sph): symplectic Euler substeps, the time-step limits of
// sph.md 1, frames redone with more substeps, and the rates of a substep (EOS, walls, momentum).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

#include "sph/equations.h"
#include "sph/kernel.h"
#include "sph/neighbour_grid.h"
#include "sph/particles.h"
#include "sph/solver.h"
#include "sph/walls.h"

namespace dmcf::sph {

// Steps the particles `ps` with the grid and lists it keeps up to date; all of them belong to the solver.
template <int D>
class Integrator {
 public:
  Integrator(const Scene& scene, const SolverParams& prm, const Kernel& kernel, Particles<D>& ps,
             NeighbourGrid<D>& grid, NeighbourLists<D>& nb)
      : prm_(prm), scene_(scene), kernel_(kernel), ps_(ps), grid_(grid), nb_(nb) {
    for (int k = 0; k < D; ++k) g_full_[k] = scene.gravity[k];
    dt_limit_ = step_limit();
    substeps_ = prm.substeps;
  }

  // One output frame of frame_dt seconds (Simulation::advance).
  bool advance(double frame_dt) {
    if (substeps_ <= 0)
      for (substeps_ = 1; frame_dt / substeps_ > dt_limit_;) substeps_ *= 2;
    const State start = save();
    for (int refinement = 0;; ++refinement) {
      const double dt = frame_dt / substeps_;
      bool ok = true;
      for (int s = 0; s < substeps_ && ok; ++s) ok = substep(dt, frame_dt);
      if (ok) break;
      restore(start);
      if (refinement == prm_.max_refinements) {
        step_limit_ = true;
        return false;
      }
      substeps_ *= 2;
    }
    return true;
  }

  // Rates on the current grid: pressure, wall extrapolation, then momentum for every fluid particle.
  // The density first advances by dt with the continuity rates; returns the max |v|^2 and |a|^2.
  std::pair<double, double> accelerations(double dt) {
    const long nf = long(ps_.nf), n = long(ps_.n);
#pragma omp parallel for schedule(static) if (ps_.parallel)
    for (long i = 0; i < nf; ++i) {
      ps_.rho[i] += dt * ps_.drho[i];
      ps_.p[i] = eos::pressure(ps_.rho[i], prm_);
      ps_.vol[i] = ps_.mass / ps_.rho[i];
    }
    const std::array<double, D> g = gravity_now();
    const double support2 = kernel_.support() * kernel_.support();
#pragma omp parallel for schedule(static) if (ps_.parallel)
    for (long w = nf; w < n; ++w) wall_state<D>(ps_, grid_, prm_, kernel_, std::size_t(w), g, support2);
    double vmax2 = 0, amax2 = 0;
#pragma omp parallel for schedule(static) if (ps_.parallel) reduction(max : vmax2, amax2)
    for (long i = 0; i < nf; ++i) {
      momentum_rate<D>(ps_, nb_, prm_, kernel_, std::size_t(i), g);
      double v2 = 0, a2 = 0;
      for (int k = 0; k < D; ++k) {
        v2 += ps_.v[i * D + k] * ps_.v[i * D + k];
        a2 += ps_.a[i * D + k] * ps_.a[i * D + k];
      }
      vmax2 = std::max(vmax2, v2);
      amax2 = std::max(amax2, a2);
    }
    return {vmax2, amax2};
  }

  double time() const { return t_; }
  int substeps() const { return substeps_; }
  bool step_limited() const { return step_limit_; }
  const std::array<double, D>& full_gravity() const { return g_full_; }
  double last_dt() const { return frame_dt_ > 0 ? frame_dt_ / substeps_ : std::numeric_limits<double>::infinity(); }

 private:
  // What a frame restarts from when it is redone with more substeps (the walls' extrapolated state included:
  // the first continuity pass reads it).
  struct State {
    std::vector<double> x, v, rho, vol, a;
    std::vector<std::size_t> id;
    double t;
  };

  State save() const {
    return {std::vector<double>(ps_.x.begin(), ps_.x.begin() + long(ps_.nf * D)), ps_.v, ps_.rho, ps_.vol, ps_.a,
            ps_.id, t_};
  }

  void restore(const State& s) {
    std::copy(s.x.begin(), s.x.end(), ps_.x.begin());
    ps_.v = s.v;
    ps_.rho = s.rho;
    ps_.vol = s.vol;
    ps_.a = s.a;
    ps_.id = s.id;
    t_ = s.t;
  }

  // The time-step limits of sph.md 1 for the start: CFL with the speed of a fall across the domain (or the
  // initial speed), force with gravity, viscosity. The first advance picks the smallest power of two of
  // substeps per frame that satisfies them.
  double step_limit() const {
    double gmag = 0, vmax = 0, extent = 0;
    for (int k = 0; k < D; ++k) {
      gmag += g_full_[k] * g_full_[k];
      extent = std::max(extent, scene_.domain[k][1] - scene_.domain[k][0]);
    }
    gmag = std::sqrt(gmag);
    for (std::size_t i = 0; i < ps_.nf; ++i) {
      double v2 = 0;
      for (int k = 0; k < D; ++k) v2 += ps_.v[i * D + k] * ps_.v[i * D + k];
      vmax = std::max(vmax, std::sqrt(v2));
    }
    const double h = kernel_.h();
    const double u_ref = std::max(vmax, std::sqrt(2 * gmag * extent));
    double dt = 0.25 * h / (prm_.c0 + u_ref);
    if (gmag > 0) dt = std::min(dt, 0.25 * std::sqrt(h / gmag));
    if (prm_.nu > 0) dt = std::min(dt, 0.125 * h * h / prm_.nu);
    return dt;
  }

  // One symplectic Euler substep: kick with the rates of the last state, drift, then the density from the new
  // positions and velocities, and the accelerations from the new density. Evaluating the continuity equation
  // with the kicked velocities is what keeps the acoustic modes stable (rates from one state for both would be
  // forward Euler for them). False when the new state violates the CFL or force limit for dt.
  bool substep(double dt, double frame_dt) {
    frame_dt_ = frame_dt;
    const long nf = long(ps_.nf);
#pragma omp parallel for schedule(static) if (ps_.parallel)
    for (long i = 0; i < nf; ++i)
      for (int k = 0; k < D; ++k) {
        ps_.v[i * D + k] += dt * ps_.a[i * D + k];
        ps_.x[i * D + k] += dt * ps_.v[i * D + k];
      }
    t_ += dt;
    grid_.sort_fluid(ps_);
    nb_.build(grid_, ps_, kernel_, kernel_.support() * kernel_.support());
#pragma omp parallel for schedule(static) if (ps_.parallel)
    for (long i = 0; i < nf; ++i) ps_.drho[i] = density_rate(ps_, nb_, std::size_t(i));
    const auto [vmax2, amax2] = accelerations(dt);
    const double h = kernel_.h();
    // Written so that NaN fails too.
    return dt <= 0.25 * h / (prm_.c0 + std::sqrt(vmax2)) && dt <= 0.25 * std::sqrt(h / std::sqrt(amax2));
  }

  std::array<double, D> gravity_now() const {
    std::array<double, D> g;
    double f = 1;
    if (prm_.gravity_ramp > 0 && t_ < prm_.gravity_ramp)
      f = 0.5 * (std::sin((-0.5 + t_ / prm_.gravity_ramp) * kPi) + 1);
    for (int k = 0; k < D; ++k) g[k] = f * g_full_[k];
    return g;
  }

  static constexpr double kPi = 3.14159265358979323846;

  const SolverParams& prm_;
  const Scene& scene_;
  const Kernel& kernel_;
  Particles<D>& ps_;
  NeighbourGrid<D>& grid_;
  NeighbourLists<D>& nb_;
  std::array<double, D> g_full_{};
  double t_ = 0, frame_dt_ = 0, dt_limit_ = 0;
  int substeps_ = 0;
  bool step_limit_ = false;
};

}  // namespace dmcf::sph
