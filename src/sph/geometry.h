// Scene geometry: fluid volumes and obstacles as signed-distance shapes, sampled on the particle lattice into
// fluid particles, wall particles (outer box walls and obstacles) and the boundary samples a data set exports.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace dmcf::sph {

using Vec3 = std::array<double, 3>;  // unused components are 0 below 3D

struct Shape {
  enum class Kind { box, ball };
  Kind kind = Kind::box;
  Vec3 center{};
  Vec3 half{};        // box half extents
  double angle = 0;   // box rotation about z in radians (2D and 3D)
  double radius = 0;  // ball radius
  // Signed distance from p (dim components), negative inside.
  double sdf(const double* p, int dim) const;
};

struct FluidBlock {
  Shape shape;
  Vec3 velocity{};
};

struct Scene {
  std::string name;
  int dim = 2;
  std::array<std::array<double, 2>, 3> domain{};  // [min, max] per dimension: the fluid's box
  bool walls = true;                              // wall particles outside every face of the domain
  Vec3 gravity{};
  std::vector<FluidBlock> fluids;
  std::vector<Shape> obstacles;
};

// Particles on the lattice x_k = domain_min_k + (i_k + 1/2) dx.
struct ParticleSetup {
  std::vector<double> fluid;           // [nf, dim]
  std::vector<double> fluid_velocity;  // [nf, dim]
  std::vector<double> wall;            // [nw, dim]: wall_layers layers of every solid next to the fluid
  std::vector<double> boundary;        // [nb, dim]: the solids' surface layer, exported with the data
  std::vector<double> boundary_normal; // [nb, dim]: unit normals pointing out of the solid, into the fluid
};

// Throws std::invalid_argument when the domain extents are not whole multiples of dx.
ParticleSetup sample_scene(const Scene& scene, double dx, int wall_layers);

// Where a point lies relative to the solids of a scene (for the diagnostics).
class SolidMap {
 public:
  SolidMap(const Scene& scene, double dx, int wall_layers);
  // Depth of p inside the deepest solid (outer walls or obstacle); negative when in the fluid region.
  double depth(const double* p) const;
  // Beyond the outer walls, or outside the domain when the scene has no walls.
  bool outside(const double* p) const;
  // max_k (|p_k - c_k| - e_k) for the domain's centre c and half extents e: > 0 outside the domain.
  double box_excess(const double* p) const;

 private:
  const Scene* scene_;
  double dx_;
  int layers_;
};

}  // namespace dmcf::sph
