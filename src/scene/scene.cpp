#include "scene/scene.h"

#include <ATen/ATen.h>

#include <cmath>
#include <cstdint>
#include <stdexcept>

#include "data/fluid_view.h"

namespace dmcf::scene {
namespace {

at::Tensor from_floats(const std::vector<float>& v, std::vector<int64_t> shape) {
  return at::from_blob(const_cast<float*>(v.data()), shape, at::kFloat).clone();
}

}  // namespace

SceneState Scene::state(int64_t t, int input_frames) const {
  SceneState s;
  s.positions = positions[t];
  s.velocities = velocities[t];
  if (input_frames > 1) s.previous = positions.slice(0, t - input_frames + 1, t);
  s.gravity = gravity;
  s.boundary = boundary;
  s.boundary_normals = boundary_normals;
  return s;
}

Scene make_scene(const data::Trajectory& t, const data::Metadata& md, const std::string& name,
                 const SceneOptions& options) {
  const auto fail = [&](const std::string& what) { throw std::runtime_error(name + ": " + what); };
  if (t.frames < 2) fail("expected at least 2 frames, found " + std::to_string(t.frames));
  // The DMCF view: fluid particles, and static non-fluid particles as boundary samples with estimated normals.
  data::Trajectory f;
  try {
    f = data::fluid_and_boundary(t, md, data::WriteOptions{});
  } catch (const std::runtime_error& e) {
    fail(e.what());
  }
  if (options.replace_dt > 0) f.dt = options.replace_dt;
  else if (!(f.dt > 0)) f.dt = options.dt;
  if (!(f.dt > 0)) fail("the data set states no time step (dt)");
  if (f.particles == 0) fail("no fluid particles (check the data set's particle roles)");
  const int64_t T = t.frames, n = f.particles;
  int64_t dim = t.dim;
  if (options.dim == 2 && t.dim == 3) {  // planar data stored in 3D: drop z when it is 0 everywhere
    try {
      data::drop_z(f, "a 2D model needs planar data (z = 0)");
    } catch (const std::runtime_error& e) {
      fail(e.what());
    }
    dim = 2;
  }

  Scene s;
  s.name = name;
  s.dim = int(dim);
  s.dt = f.dt;
  s.positions = from_floats(f.position, {T, n, dim});
  if (!t.velocity.empty()) {
    s.velocities = from_floats(f.velocity, {T, n, dim});
  } else {  // backward differences: the velocity that brought the particles to frame t
    s.velocities = at::zeros({T, n, dim}, at::kFloat);
    s.velocities.slice(0, 1) = (s.positions.slice(0, 1) - s.positions.slice(0, 0, T - 1)) / f.dt;
    s.first_frame = 1;
  }
  const int64_t nb = f.boundary_points();
  s.boundary = nb ? from_floats(f.boundary_position, {nb, dim}) : at::zeros({0, dim}, at::kFloat);
  s.boundary_normals = nb ? from_floats(f.boundary_normal, {nb, dim}) : at::zeros({0, dim}, at::kFloat);

  std::vector<double> g;
  if (!f.gravity.empty()) g.assign(f.gravity.begin(), f.gravity.end());
  else if (!options.gravity.empty()) g = options.gravity;
  else {
    g.assign(std::size_t(dim), 0.0);
    g[1] = -9.81;
  }
  if (int64_t(g.size()) != dim)
    fail("gravity: expected " + std::to_string(dim) + " components, found " + std::to_string(g.size()));
  s.gravity = at::tensor(g, at::kDouble).to(at::kFloat);

  std::vector<int64_t> fluid;
  for (int64_t i = 0; i < t.particles; ++i) {
    const auto it = md.roles.find(t.particle_type[std::size_t(i)]);
    if (it != md.roles.end() && it->second == data::Role::fluid) fluid.push_back(i);
  }
  s.fluid_index = at::tensor(fluid, at::kLong);
  s.particle_type = at::tensor(t.particle_type, at::kLong);
  // Every particle a fluid one (and no z dropped): the positions are all of them, not held twice.
  s.all_positions = fluid.size() == std::size_t(t.particles) && dim == t.dim
                        ? s.positions
                        : from_floats(t.position, {T, t.particles, t.dim}).slice(2, 0, dim).contiguous();
  return s;
}

std::size_t kept_trajectories(std::size_t n, double fraction) {
  return std::min(n, std::max<std::size_t>(1, std::size_t(std::ceil(fraction * double(n) - 1e-9))));
}

std::string trajectory_name(const std::string& split, std::size_t k) {
  char id[24];
  std::snprintf(id, sizeof id, "%05zu", k);
  return split + "/" + id;
}

std::vector<Scene> load_split(const data::DataSet& ds, const std::string& split, const SceneOptions& options,
                              double fraction) {
  const data::Split& sp = ds.split(split);
  data::Trajectory t;
  // A fraction needs the count first: a pass over the headers (cheap for HDF5), so that only the trajectories
  // kept are read whole.
  std::size_t keep = SIZE_MAX;
  if (fraction < 1) {
    std::size_t n = 0;
    for (auto headers = ds.open(sp, data::ReadOptions{false}); headers->next(t);) ++n;
    keep = kept_trajectories(n, fraction);
  }
  std::vector<Scene> scenes;
  auto reader = ds.open(sp);
  for (std::size_t k = 0; k < keep && reader->next(t); ++k)
    scenes.push_back(make_scene(t, ds.metadata, trajectory_name(split, k), options));
  if (scenes.empty()) throw std::runtime_error(ds.path + ": split '" + split + "' has no trajectories");
  return scenes;
}

Scene tank(int64_t n, double spacing, int64_t frames, double dt) {
  const int64_t cols = static_cast<int64_t>(std::ceil(std::sqrt(double(n))));
  const at::Tensor i = at::arange(n);
  const at::Tensor x0 = at::stack({i.remainder(cols), i.div(cols, "floor")}, 1).to(at::kFloat) * spacing + spacing;
  const int64_t m = 300;
  const double side = double(m) * spacing / 2;
  const at::Tensor w = at::arange(m).to(at::kFloat) * (spacing / 2), lo = at::zeros({m}), hi = at::full({m}, side);
  Scene s;
  s.name = "tank";
  s.dim = 2;
  s.dt = dt;
  s.gravity = at::tensor({0.0f, -9.81f});
  const at::Tensor v0 = at::randn(x0.sizes()) * 0.1;
  std::vector<at::Tensor> x, v;
  for (int64_t t = 0; t < frames; ++t) {
    const double time = double(t) * dt;
    v.push_back(v0 + s.gravity * time);
    x.push_back(x0 + v0 * time + s.gravity * (0.5 * time * time));
  }
  s.positions = at::stack(x);
  s.velocities = at::stack(v);
  s.boundary = at::cat({at::stack({w, lo}, 1), at::stack({w, hi}, 1), at::stack({lo, w}, 1), at::stack({hi, w}, 1)});
  s.boundary_normals = at::cat({at::stack({lo, lo + 1}, 1), at::stack({lo, lo - 1}, 1), at::stack({lo + 1, lo}, 1),
                                at::stack({lo - 1, lo}, 1)});
  s.fluid_index = at::arange(n);
  s.particle_type = at::zeros({n}, at::kLong);
  s.all_positions = s.positions;
  return s;
}

TrajectoryInfo info_of(const Scene& s) { return {s.name, s.dim, s.dt, s.frames(), s.first_frame, s.particles()}; }

void check_compatible(const StepModel& model, const TrajectoryInfo& scene, const std::string& model_name, bool any_dt) {
  if (model.dim() != scene.dim)
    throw std::runtime_error(model_name + " is a " + std::to_string(model.dim()) + "D model; " + scene.name + " is " +
                             std::to_string(scene.dim) + "D");
  if (const std::string m = dt_mismatch(model, scene, model_name); !any_dt && !m.empty()) throw std::runtime_error(m);
}

std::string dt_mismatch(const StepModel& model, const TrajectoryInfo& scene, const std::string& model_name) {
  if (std::abs(model.dt() - scene.dt) <= 1e-6 * scene.dt) return "";
  return model_name + " steps dt = " + std::to_string(model.dt()) + " s; " + scene.name + " has frames dt = " +
         std::to_string(scene.dt) + " s apart";
}

SceneState advance(const SceneState& state, const StepResult& step) {
  SceneState next = state;
  if (state.previous.defined() && state.previous.size(0) > 0)
    next.previous = at::cat({state.previous.slice(0, 1), state.positions.unsqueeze(0)}, 0);
  next.positions = step.positions;
  next.velocities = step.velocities;
  return next;
}

}  // namespace dmcf::scene
