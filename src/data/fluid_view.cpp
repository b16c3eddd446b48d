#include "data/fluid_view.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "data/boundary.h"

namespace dmcf::data {

std::string first_nonzero_z(const Trajectory& t) {
  if (t.dim != 3) return "dim " + std::to_string(t.dim);
  const std::size_t n = std::size_t(std::max<std::int64_t>(t.particles, 1));
  const std::pair<const char*, const std::vector<float>*> arrays[] = {
      {"position", &t.position}, {"velocity", &t.velocity}, {"gravity", &t.gravity},
      {"boundary sample", &t.boundary_position}, {"boundary normal", &t.boundary_normal}};
  for (const auto& [name, v] : arrays)
    for (std::size_t k = 2; k < v->size(); k += 3) {
      if ((*v)[k] == 0) continue;
      const std::size_t row = k / 3;
      const bool per_frame = v == &t.position || v == &t.velocity;
      return std::string(name) + " z = " + std::to_string((*v)[k]) +
             (per_frame ? " at frame " + std::to_string(row / n) + ", particle " + std::to_string(row % n)
                        : v == &t.gravity ? std::string() : " at row " + std::to_string(row));
    }
  return "";
}

void drop_z(Trajectory& t, const std::string& expected) {
  const std::string z = first_nonzero_z(t);
  if (!z.empty()) throw std::runtime_error(expected + ", but " + z);
  for (auto* v : {&t.position, &t.velocity, &t.gravity, &t.boundary_position, &t.boundary_normal}) {
    std::size_t o = 0;
    for (std::size_t k = 0; k < v->size(); ++k)
      if (k % 3 != 2) (*v)[o++] = (*v)[k];
    v->resize(o);
  }
  t.dim = 2;
}

Trajectory fluid_and_boundary(const Trajectory& t, const Metadata& md, const WriteOptions& options) {
  const std::size_t n = std::size_t(t.particles), dim = std::size_t(t.dim), frames = std::size_t(t.frames);
  std::vector<std::size_t> fluid, solid;
  for (std::size_t i = 0; i < n; ++i) {
    const auto it = md.roles.find(t.particle_type[i]);
    (it != md.roles.end() && it->second == Role::fluid ? fluid : solid).push_back(i);
  }
  Trajectory out;
  out.key = t.key;
  out.dim = t.dim;
  out.frames = t.frames;
  out.particles = std::int64_t(fluid.size());
  out.dt = t.dt > 0 ? t.dt : md.dt;
  out.gravity = t.gravity;
  out.scene_id = t.scene_id;
  out.boundary_position = t.boundary_position;
  out.boundary_normal = t.boundary_normal;
  const auto gather = [&](const std::vector<float>& per_frame, std::vector<float>& dst) {
    if (per_frame.empty()) return;
    dst.reserve(frames * fluid.size() * dim);
    for (std::size_t f = 0; f < frames; ++f)
      for (std::size_t i : fluid)
        dst.insert(dst.end(), per_frame.begin() + std::ptrdiff_t((f * n + i) * dim),
                   per_frame.begin() + std::ptrdiff_t((f * n + i + 1) * dim));
  };
  gather(t.position, out.position);
  gather(t.velocity, out.velocity);
  for (std::size_t i : fluid) {
    out.particle_type.push_back(t.particle_type[i]);
    if (!t.mass.empty()) out.mass.push_back(t.mass[i]);
    if (!t.viscosity.empty()) out.viscosity.push_back(t.viscosity[i]);
  }
  if (out.velocity.empty() && out.dt > 0 && frames >= 2)
    out.velocity = forward_difference_velocity(out.position, frames, fluid.size() * dim, out.dt);

  // Non-fluid particles can only be static boundary samples in DMCF data.
  std::vector<float> points;
  for (std::size_t i : solid) {
    for (std::size_t f = 1; f < frames; ++f)
      if (!std::equal(t.position.begin() + std::ptrdiff_t(i * dim), t.position.begin() + std::ptrdiff_t((i + 1) * dim),
                      t.position.begin() + std::ptrdiff_t((f * n + i) * dim))) {
        const auto it = md.roles.find(t.particle_type[i]);
        throw std::runtime_error("trajectory " + std::to_string(t.key) + ": particle " + std::to_string(i) +
                                 " (type " + std::to_string(t.particle_type[i]) + ", " +
                                 (it == md.roles.end() ? "no role" : role_name(it->second)) + ") moves in frame " +
                                 std::to_string(f) + "; DMCF holds fluid particles and static boundary samples only");
      }
    points.insert(points.end(), t.position.begin() + std::ptrdiff_t(i * dim),
                  t.position.begin() + std::ptrdiff_t((i + 1) * dim));
  }
  const bool add_walls = t.boundary_position.empty() && options.walls && options.walls->layers > 0 &&
                         md.bounds.size() == dim;
  if (!points.empty()) {
    double sigma = options.normal_sigma;
    if (!(sigma > 0)) {
      // Half a cell of a 65-cell grid over the outer extent of the walls (of the points, without bounds).
      double extent = 0;
      for (std::size_t d = 0; d < dim; ++d) {
        double lo = INFINITY, hi = -INFINITY;
        if (md.bounds.size() == dim) {
          const double wall = add_walls ? options.walls->layers * options.walls->spacing : 0;
          lo = md.bounds[d][0] - wall;
          hi = md.bounds[d][1] + wall;
        } else {
          for (std::size_t p = d; p < points.size(); p += dim) lo = std::min(lo, double(points[p])), hi = std::max(hi, double(points[p]));
        }
        extent = std::max(extent, hi - lo);
      }
      sigma = 0.5 * extent / 65;
    }
    if (!(sigma > 0)) throw std::runtime_error("trajectory " + std::to_string(t.key) +
                                               ": cannot estimate boundary normals: the boundary particles span no extent");
    const std::vector<float> normals = estimate_normals(points, t.dim, sigma);
    out.boundary_position.insert(out.boundary_position.end(), points.begin(), points.end());
    out.boundary_normal.insert(out.boundary_normal.end(), normals.begin(), normals.end());
  }
  if (add_walls) sample_walls(md.bounds, *options.walls, out.boundary_position, out.boundary_normal);
  return out;
}

}  // namespace dmcf::data
