// A weakly compressible SPH solver with the generalized wall boundary condition of Adami, Hu & Adams (2012),
// sph.md 1: Tait EOS, continuity equation, Adami pressure and viscosity terms, artificial viscosity, wall
// particles with extrapolated pressure and ghost velocities, symplectic Euler time stepping in float64.
// Dimension-generic (1D, 2D, 3D). Pair terms are evaluated as exact negations, each particle gathers its own
// sums in a fixed neighbour order, so results are bit-identical for any thread count and momentum is conserved
// to rounding.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "sph/geometry.h"
#include "sph/kernel.h"

namespace dmcf::sph {

struct SolverParams {
  double dx = 0.01;           // particle spacing (2 x particle radius)
  double rho0 = 1000;         // rest density
  double c0 = 55;             // artificial speed of sound
  double gamma = 7;           // Tait exponent
  double h_ratio = 1;         // smoothing length / dx
  KernelType kernel = KernelType::quintic;
  double nu = 0;              // physical kinematic viscosity
  double alpha = 0.1;         // artificial viscosity coefficient
  double gravity_ramp = 0;    // t_damp: gravity ramps up smoothly over this time (0: none)
  int wall_layers = 3;        // wall particle layers in every solid
  int substeps = 0;           // substeps per frame; 0: chosen from the CFL, viscous and force limits
  int max_refinements = 3;    // doublings of the substeps allowed when a limit is violated
};

// The state of one frame, checked by the scene generator.
struct Diagnostics {
  double time = 0;
  double max_density_error = 0;   // max |rho/rho0 - 1| over the fluid
  double mean_density_error = 0;
  double max_speed = 0;
  double cfl_speed = 0;           // the largest speed the current substep satisfies the CFL limit for
  bool finite = true;             // no NaN or infinity in positions, velocities, densities
  long in_solid = 0;              // fluid particles deeper than one spacing inside a solid (past the first
                                  // wall layer; the lattice walls of a rotated box are staircases of dx)
  long outside = 0;               // fluid particles beyond the walls (outside the domain without walls)
  double energy = 0;              // kinetic + potential (full gravity) + elastic energy of the fluid
  int substeps = 0;               // substeps per frame now
  bool step_limit = false;        // a limit stayed violated after every allowed refinement
};

class Simulation {
 public:
  Simulation(const Scene& scene, const SolverParams& params);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  // One output frame of frame_dt seconds in a fixed number of substeps; when the CFL or force limit is violated
  // the frame is redone with twice the substeps (kept for the rest of the run). Returns false when the limit
  // stays violated after max_refinements doublings (the state is then the frame's start).
  bool advance(double frame_dt);

  Diagnostics diagnostics() const;
  int dim() const;
  std::size_t fluid_count() const;
  double time() const;
  const ParticleSetup& setup() const;

  // Fluid state ordered by the particles' initial index, [n, dim] or [n].
  std::vector<double> positions() const;
  std::vector<double> velocities() const;
  std::vector<double> densities() const;
  std::vector<double> pressures() const;
  Vec3 momentum() const;  // sum m v, summed in index order
  // Positions and velocities as float32 [n, dim] in index order (one frame of a trajectory).
  void write_frame(float* position, float* velocity) const;

  struct Core;

 private:
  std::unique_ptr<Core> core_;
};

// Tait equation of state and its inverse; p0 = rho0 c0^2 / gamma.
double tait_pressure(double rho, const SolverParams& p);
double tait_density(double pressure, const SolverParams& p);

}  // namespace dmcf::sph
