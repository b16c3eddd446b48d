#include "sph/geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace dmcf::sph {

double Shape::sdf(const double* p, int dim) const {
  double d[3] = {0, 0, 0};
  for (int k = 0; k < dim; ++k) d[k] = p[k] - center[k];
  if (kind == Kind::ball) return std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) - radius;
  if (dim >= 2 && angle != 0) {
    // Into the box's frame: rotate by -angle.
    const double c = std::cos(angle), s = std::sin(angle);
    const double x = c * d[0] + s * d[1], y = -s * d[0] + c * d[1];
    d[0] = x;
    d[1] = y;
  }
  double outside = 0, inside = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < dim; ++k) {
    const double q = std::abs(d[k]) - half[k];
    outside += q > 0 ? q * q : 0;
    inside = std::max(inside, q);
  }
  return std::sqrt(outside) + std::min(inside, 0.0);
}

namespace {

struct Lattice {
  int dim;
  double dx;
  std::array<long, 3> lo{}, count{1, 1, 1};  // index range per dimension, walls included
  const Scene* scene;

  void point(const std::array<long, 3>& i, double* p) const {
    for (int k = 0; k < dim; ++k) p[k] = scene->domain[k][0] + (double(i[k]) + 0.5) * dx;
  }
};

Lattice make_lattice(const Scene& scene, double dx, int layers) {
  Lattice l{scene.dim, dx, {}, {1, 1, 1}, &scene};
  for (int k = 0; k < scene.dim; ++k) {
    const double cells = (scene.domain[k][1] - scene.domain[k][0]) / dx;
    const long n = std::lround(cells);
    if (n < 1 || std::abs(cells - double(n)) > 1e-6)
      throw std::invalid_argument("domain extent " + std::to_string(scene.domain[k][1] - scene.domain[k][0]) +
                                  " along axis " + std::to_string(k) + " is not a whole multiple of the spacing " +
                                  std::to_string(dx));
    l.lo[k] = -layers;
    l.count[k] = n + 2 * layers;
  }
  return l;
}

// Unit normal of the outer walls at p: out of the wall, into the domain, along the axes where p lies outside.
void wall_normal(const Scene& s, const double* p, double* n) {
  double len = 0;
  for (int k = 0; k < s.dim; ++k) {
    const double c = 0.5 * (s.domain[k][0] + s.domain[k][1]), e = 0.5 * (s.domain[k][1] - s.domain[k][0]);
    n[k] = std::abs(p[k] - c) > e ? (p[k] > c ? -1.0 : 1.0) : 0.0;
    len += n[k] * n[k];
  }
  for (int k = 0; k < s.dim; ++k) n[k] /= std::sqrt(len);
}

// Unit gradient of the obstacle's signed distance (out of the solid) by central differences.
void obstacle_normal(const Shape& sh, int dim, double dx, const double* p, double* n) {
  const double eps = 1e-4 * dx;
  double len = 0;
  for (int k = 0; k < dim; ++k) {
    double a[3] = {p[0], dim > 1 ? p[1] : 0, dim > 2 ? p[2] : 0}, b[3] = {a[0], a[1], a[2]};
    a[k] += eps;
    b[k] -= eps;
    n[k] = sh.sdf(a, dim) - sh.sdf(b, dim);
    len += n[k] * n[k];
  }
  for (int k = 0; k < dim; ++k) n[k] = len > 0 ? n[k] / std::sqrt(len) : 0.0;
}

}  // namespace

ParticleSetup sample_scene(const Scene& scene, double dx, int wall_layers) {
  const Lattice lat = make_lattice(scene, dx, wall_layers);
  const SolidMap solids(scene, dx, wall_layers);
  const int dim = scene.dim;
  const double depth_max = wall_layers * dx;
  ParticleSetup out;
  std::array<long, 3> i{};
  double p[3] = {0, 0, 0}, n[3] = {0, 0, 0};
  for (i[2] = 0; i[2] < lat.count[2]; ++i[2])
    for (i[1] = 0; i[1] < lat.count[1]; ++i[1])
      for (i[0] = 0; i[0] < lat.count[0]; ++i[0]) {
        std::array<long, 3> idx{};
        for (int k = 0; k < dim; ++k) idx[k] = i[k] + lat.lo[k];
        lat.point(idx, p);
        const double excess = solids.box_excess(p);
        if (excess > 0) {
          if (!scene.walls) continue;
          out.wall.insert(out.wall.end(), p, p + dim);
          if (excess < dx) {  // the layer touching the domain is the surface
            wall_normal(scene, p, n);
            out.boundary.insert(out.boundary.end(), p, p + dim);
            out.boundary_normal.insert(out.boundary_normal.end(), n, n + dim);
          }
          continue;
        }
        const Shape* deepest = nullptr;
        double sd = std::numeric_limits<double>::infinity();
        for (const auto& ob : scene.obstacles) {
          const double d = ob.sdf(p, dim);
          if (d < sd) sd = d, deepest = &ob;
        }
        if (sd < 0) {
          if (sd < -depth_max) continue;  // beyond the kernel's reach
          out.wall.insert(out.wall.end(), p, p + dim);
          if (sd > -dx) {
            obstacle_normal(*deepest, dim, dx, p, n);
            out.boundary.insert(out.boundary.end(), p, p + dim);
            out.boundary_normal.insert(out.boundary_normal.end(), n, n + dim);
          }
          continue;
        }
        for (const auto& f : scene.fluids)
          if (f.shape.sdf(p, dim) < 0) {
            out.fluid.insert(out.fluid.end(), p, p + dim);
            out.fluid_velocity.insert(out.fluid_velocity.end(), f.velocity.begin(), f.velocity.begin() + dim);
            break;
          }
      }
  return out;
}

SolidMap::SolidMap(const Scene& scene, double dx, int wall_layers) : scene_(&scene), dx_(dx), layers_(wall_layers) {}

double SolidMap::box_excess(const double* p) const {
  double q = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < scene_->dim; ++k) {
    const double c = 0.5 * (scene_->domain[k][0] + scene_->domain[k][1]);
    const double e = 0.5 * (scene_->domain[k][1] - scene_->domain[k][0]);
    q = std::max(q, std::abs(p[k] - c) - e);
  }
  return q;
}

double SolidMap::depth(const double* p) const {
  double d = scene_->walls ? box_excess(p) : -std::numeric_limits<double>::infinity();
  for (const auto& ob : scene_->obstacles) d = std::max(d, -ob.sdf(p, scene_->dim));
  return d;
}

bool SolidMap::outside(const double* p) const {
  return box_excess(p) > (scene_->walls ? layers_ * dx_ : 0.0);
}

}  // namespace dmcf::sph
