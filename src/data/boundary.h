// Boundary samples for models that need wall particles with normals (DMCF, CConv), for data whose walls are
// implicit (GNS "bounds") or whose boundary particles carry no normals (formats.md 1.4).
#pragma once

#include <array>
#include <vector>

namespace dmcf::data {

// The reference DMCF conversion of WaterRamps: 13 layers at spacing 1/130 around [0.1, 0.9]^2, which fills
// [0, 0.1] and [0.9, 1] (6084 points).
struct WallSampling {
  int layers = 13;             // lattice layers outside each face; 0 adds no walls
  double spacing = 1.0 / 130;  // lattice spacing in position units
};

// Lattice points (cell centres at `spacing`) in `layers` layers outside every face of the box `bounds` (the
// fluid's domain), appended to `points` [n, dim]; `normals` gets unit normals pointing into the box, along the
// axis on which the point lies farthest outside (the first such axis on a tie). Throws std::runtime_error when
// that would be more than 2^24 points (a spacing that does not fit the bounds' units).
void sample_walls(const std::vector<std::array<double, 2>>& bounds, const WallSampling& s, std::vector<float>& points,
                  std::vector<float>& normals);

// Normals of static boundary particles from their neighbourhood: n_i = -sum_j d_ij exp(-|d_ij|^2 / sigma^2),
// d_ij = x_j - x_i, over j within 3 sigma, normalised: they point away from the mass of the neighbours (out of
// the solid). A symmetric neighbourhood (inside a solid) gives a zero vector. The reference conversion uses
// sigma = 0.5 cells of a grid of resolution 65 over the domain.
std::vector<float> estimate_normals(const std::vector<float>& points, int dim, double sigma);

}  // namespace dmcf::data
