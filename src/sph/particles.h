// The solver's particle arrays (internal to src/sph): fluid particles first, in grid order, then the walls.
#pragma once

#include <cstddef>
#include <vector>

namespace dmcf::sph {

template <int D>
struct Particles {
  std::size_t nf = 0, nw = 0, n = 0;  // fluid, wall and all particles
  double mass = 0;
  std::vector<double> x, v, rho, p, vol;  // fluid first, then walls (ghost velocity, extrapolated state)
  std::vector<double> a, drho;            // fluid only
  std::vector<std::size_t> id;            // initial index of the fluid particle in each slot
  bool parallel = false;                  // threads only pay off above a few thousand particles
};

}  // namespace dmcf::sph
