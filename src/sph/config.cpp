#include "sph/config.h"

#include <yaml-cpp/yaml.h>

#include "config/yaml_reader.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace dmcf::sph {

namespace {

constexpr double kPi = 3.14159265358979323846;

// The typed readers of dmcf_config plus the geometric values of scene files.
class Reader : public config::YamlReader {
 public:
  using YamlReader::YamlReader;

  Vec3 vector(const YAML::Node& n, const std::string& path, int dim) const {
    if (!n.IsSequence() || int(n.size()) != dim) expected(n, path, "a list of " + std::to_string(dim) + " numbers");
    Vec3 v{};
    for (int k = 0; k < dim; ++k) v[k] = number(n[k], path + "[" + std::to_string(k) + "]");
    return v;
  }
  std::array<double, 2> range(const YAML::Node& n, const std::string& path) const {
    if (!n.IsSequence() || n.size() != 2) expected(n, path, "[min, max]");
    const std::array<double, 2> r{number(n[0], path + "[0]"), number(n[1], path + "[1]")};
    if (r[0] > r[1]) expected(n, path, "[min, max] with min <= max");
    return r;
  }
  std::array<long, 2> count_range(const YAML::Node& n, const std::string& path) const {
    if (!n.IsSequence() || n.size() != 2) expected(n, path, "[min, max] counts");
    const std::array<long, 2> r{integer(n[0], path + "[0]", 0), integer(n[1], path + "[1]", 0)};
    if (r[0] > r[1]) expected(n, path, "[min, max] with min <= max");
    return r;
  }
  std::array<std::array<double, 2>, 3> domain(const YAML::Node& n, const std::string& path, int dim) const {
    if (!n.IsSequence() || int(n.size()) != dim) expected(n, path, "a list of " + std::to_string(dim) + " [min, max]");
    std::array<std::array<double, 2>, 3> d{};
    for (int k = 0; k < dim; ++k) {
      d[k] = range(n[k], path + "[" + std::to_string(k) + "]");
      if (!(d[k][1] > d[k][0])) expected(n[k], path, "[min, max] with min < max");
    }
    return d;
  }

};

void read_solver(const Reader& r, const YAML::Node& n, SolverParams& s) {
  r.keys(n, "solver",
         {"spacing", "density", "sound_speed", "gamma", "kernel", "smoothing_ratio", "viscosity",
          "artificial_viscosity", "gravity_ramp", "wall_layers", "substeps", "max_refinements"});
  if (n["spacing"]) s.dx = r.positive(n["spacing"], "solver.spacing");
  if (n["density"]) s.rho0 = r.positive(n["density"], "solver.density");
  if (n["sound_speed"]) s.c0 = r.positive(n["sound_speed"], "solver.sound_speed");
  if (n["gamma"]) s.gamma = r.positive(n["gamma"], "solver.gamma");
  if (n["kernel"]) {
    try {
      s.kernel = kernel_from_name(r.text(n["kernel"], "solver.kernel"));
    } catch (const std::invalid_argument& e) {
      r.fail(n["kernel"], "solver.kernel", e.what());
    }
  }
  if (n["smoothing_ratio"]) s.h_ratio = r.positive(n["smoothing_ratio"], "solver.smoothing_ratio");
  if (n["viscosity"]) s.nu = r.non_negative(n["viscosity"], "solver.viscosity");
  if (n["artificial_viscosity"]) s.alpha = r.non_negative(n["artificial_viscosity"], "solver.artificial_viscosity");
  if (n["gravity_ramp"]) s.gravity_ramp = r.non_negative(n["gravity_ramp"], "solver.gravity_ramp");
  if (n["wall_layers"]) s.wall_layers = int(r.integer(n["wall_layers"], "solver.wall_layers", 1));
  if (n["substeps"]) s.substeps = int(r.integer(n["substeps"], "solver.substeps", 0));
  if (n["max_refinements"]) s.max_refinements = int(r.integer(n["max_refinements"], "solver.max_refinements", 0));
}

void read_limits(const Reader& r, const YAML::Node& n, Limits& l) {
  r.keys(n, "limits", {"max_density_error", "max_mean_density_error", "max_mach", "energy_rise", "max_attempts"});
  if (n["max_density_error"]) l.max_density_error = r.positive(n["max_density_error"], "limits.max_density_error");
  if (n["max_mean_density_error"])
    l.max_mean_density_error = r.positive(n["max_mean_density_error"], "limits.max_mean_density_error");
  if (n["max_mach"]) l.max_mach = r.positive(n["max_mach"], "limits.max_mach");
  if (n["energy_rise"]) l.energy_rise = r.positive(n["energy_rise"], "limits.energy_rise");
  if (n["max_attempts"]) l.max_attempts = int(r.integer(n["max_attempts"], "limits.max_attempts", 1));
}

Shape read_shape(const Reader& r, const YAML::Node& item, const std::string& path, int dim) {
  Shape s;
  if (item["box"]) {
    const YAML::Node b = item["box"];
    const std::string p = path + ".box";
    r.keys(b, p, {"min", "max", "center", "size", "angle"});
    if (b["min"] || b["max"]) {
      if (!b["min"] || !b["max"] || b["center"] || b["size"]) r.fail(b, p, "expected min and max, or center and size");
      const Vec3 lo = r.vector(b["min"], p + ".min", dim), hi = r.vector(b["max"], p + ".max", dim);
      for (int k = 0; k < dim; ++k) {
        if (!(hi[k] > lo[k])) r.fail(b, p, "expected max > min along every axis");
        s.center[k] = 0.5 * (lo[k] + hi[k]);
        s.half[k] = 0.5 * (hi[k] - lo[k]);
      }
    } else {
      if (!b["center"] || !b["size"]) r.fail(b, p, "expected min and max, or center and size");
      s.center = r.vector(b["center"], p + ".center", dim);
      const Vec3 size = r.vector(b["size"], p + ".size", dim);
      for (int k = 0; k < dim; ++k) {
        if (!(size[k] > 0)) r.fail(b, p + ".size", "expected sizes > 0");
        s.half[k] = 0.5 * size[k];
      }
    }
    if (b["angle"]) s.angle = r.number(b["angle"], p + ".angle") * kPi / 180;
    return s;
  }
  if (item["ball"]) {
    const YAML::Node b = item["ball"];
    const std::string p = path + ".ball";
    r.keys(b, p, {"center", "radius"});
    if (!b["center"] || !b["radius"]) r.fail(b, p, "expected center and radius");
    s.kind = Shape::Kind::ball;
    s.center = r.vector(b["center"], p + ".center", dim);
    s.radius = r.positive(b["radius"], p + ".radius");
    return s;
  }
  r.fail(item, path, "expected a box or a ball");
}

FixedScene read_scene(const Reader& r, const YAML::Node& n, const std::string& path, const GeneratorConfig& c,
                      std::size_t index) {
  r.keys(n, path, {"name", "split", "gravity", "domain", "walls", "fluids", "obstacles"});
  FixedScene f;
  f.split = n["split"] ? r.text(n["split"], path + ".split") : "test";
  Scene& s = f.scene;
  s.dim = c.dim;
  s.name = n["name"] ? r.text(n["name"], path + ".name") : "scene_" + std::to_string(index);
  s.domain = n["domain"] ? r.domain(n["domain"], path + ".domain", c.dim) : c.domain;
  s.walls = n["walls"] ? r.boolean(n["walls"], path + ".walls") : c.walls;
  if (n["gravity"]) s.gravity = r.vector(n["gravity"], path + ".gravity", c.dim);
  const YAML::Node fl = n["fluids"];
  if (!fl || !fl.IsSequence() || fl.size() == 0) r.expected(fl ? fl : n, path + ".fluids", "a list of fluid volumes");
  for (std::size_t i = 0; i < fl.size(); ++i) {
    const std::string p = path + ".fluids[" + std::to_string(i) + "]";
    r.keys(fl[i], p, {"box", "ball", "velocity"});
    FluidBlock b;
    b.shape = read_shape(r, fl[i], p, c.dim);
    if (fl[i]["velocity"]) b.velocity = r.vector(fl[i]["velocity"], p + ".velocity", c.dim);
    s.fluids.push_back(b);
  }
  if (const YAML::Node ob = n["obstacles"]) {
    if (!ob.IsSequence()) r.expected(ob, path + ".obstacles", "a list of boxes and balls");
    for (std::size_t i = 0; i < ob.size(); ++i) {
      const std::string p = path + ".obstacles[" + std::to_string(i) + "]";
      r.keys(ob[i], p, {"box", "ball"});
      s.obstacles.push_back(read_shape(r, ob[i], p, c.dim));
    }
  }
  return f;
}

RandomRecipe read_random(const Reader& r, const YAML::Node& n) {
  r.keys(n, "random", {"splits", "fluids", "fluid_size", "obstacles", "obstacle_size", "gravity", "min_particles"});
  RandomRecipe rr;
  const YAML::Node sp = n["splits"];
  if (!sp || !sp.IsMap() || sp.size() == 0) r.expected(sp ? sp : n, "random.splits", "a map of split names to counts");
  for (const auto& kv : sp) {
    const std::string name = kv.first.Scalar();
    rr.splits.emplace_back(name, r.integer(kv.second, "random.splits." + name, 0));
  }
  if (n["fluids"]) rr.fluids = r.count_range(n["fluids"], "random.fluids");
  if (rr.fluids[0] < 1) r.expected(n["fluids"], "random.fluids", "at least one fluid volume");
  if (n["fluid_size"]) rr.fluid_size = r.range(n["fluid_size"], "random.fluid_size");
  if (n["obstacles"]) rr.obstacles = r.count_range(n["obstacles"], "random.obstacles");
  if (n["obstacle_size"]) rr.obstacle_size = r.range(n["obstacle_size"], "random.obstacle_size");
  if (n["gravity"]) rr.gravity = r.range(n["gravity"], "random.gravity");
  if (n["min_particles"]) rr.min_particles = r.integer(n["min_particles"], "random.min_particles", 1);
  if (!(rr.fluid_size[0] > 0)) r.expected(n["fluid_size"], "random.fluid_size", "sizes > 0");
  if (!(rr.obstacle_size[0] > 0)) r.expected(n["obstacle_size"], "random.obstacle_size", "sizes > 0");
  return rr;
}

// SplitMix64: small, fast and the same on every platform (std distributions are not).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform(double a, double b) { return a + (b - a) * double(next() >> 11) * 0x1.0p-53; }
  long integer(long lo, long hi) { return lo + long(next() % std::uint64_t(hi - lo + 1)); }

 private:
  std::uint64_t s_;
};

// A box or ball of size U[size] placed uniformly inside the domain.
Shape random_shape(Rng& rng, const std::array<double, 2>& size, const Scene& s, bool rotate) {
  Shape sh;
  if (rng.uniform(0, 1) < 0.5) {
    sh.kind = Shape::Kind::ball;
    sh.radius = 0.5 * rng.uniform(size[0], size[1]);
  } else {
    for (int k = 0; k < s.dim; ++k) sh.half[k] = 0.5 * rng.uniform(size[0], size[1]);
    if (rotate && s.dim >= 2) sh.angle = rng.uniform(0, kPi / 2);
  }
  for (int k = 0; k < s.dim; ++k) {
    const double e = sh.kind == Shape::Kind::ball ? sh.radius : sh.half[k];
    const double lo = s.domain[k][0] + e, hi = s.domain[k][1] - e;
    sh.center[k] = lo < hi ? rng.uniform(lo, hi) : 0.5 * (s.domain[k][0] + s.domain[k][1]);
  }
  return sh;
}

}  // namespace

GeneratorConfig parse_config(const std::string& yaml, const std::string& file) {
  const YAML::Node root = config::parse_yaml(yaml, file);
  const Reader r(file);
  r.keys(root, "", {"name", "dim", "seed", "frames", "frame_dt", "domain", "walls", "connectivity_radius", "solver",
                    "limits", "random", "scenes"});
  GeneratorConfig c;
  c.file = file;
  if (!root["dim"]) r.fail(root, "dim", "expected 1, 2 or 3, found nothing");
  c.dim = int(r.integer(root["dim"], "dim", 1));
  if (c.dim > 3) r.expected(root["dim"], "dim", "1, 2 or 3");
  c.name = root["name"] ? r.text(root["name"], "name") : "";
  if (root["seed"]) c.seed = std::uint64_t(r.integer(root["seed"], "seed", 0));
  if (root["frames"]) c.frames = r.integer(root["frames"], "frames", 1);
  if (root["frame_dt"]) c.frame_dt = r.positive(root["frame_dt"], "frame_dt");
  for (int k = 0; k < c.dim; ++k) c.domain[k] = {0.0, 1.0};
  if (root["domain"]) c.domain = r.domain(root["domain"], "domain", c.dim);
  if (root["walls"]) c.walls = r.boolean(root["walls"], "walls");
  if (root["solver"]) read_solver(r, root["solver"], c.solver);
  if (root["limits"]) read_limits(r, root["limits"], c.limits);
  c.connectivity_radius = root["connectivity_radius"] ? r.positive(root["connectivity_radius"], "connectivity_radius")
                                                      : 2.25 * c.solver.dx;
  if (root["random"]) c.random = read_random(r, root["random"]);
  if (const YAML::Node sc = root["scenes"]) {
    if (!sc.IsSequence()) r.expected(sc, "scenes", "a list of scenes");
    for (std::size_t i = 0; i < sc.size(); ++i) c.scenes.push_back(read_scene(r, sc[i], "scenes[" + std::to_string(i) + "]", c, i));
  }
  if (!c.random && c.scenes.empty()) r.fail(root, "scenes", "expected a list of scenes or a random recipe, found neither");
  return c;
}

GeneratorConfig load_config(const std::string& file) { return parse_config(config::read_config_file(file), file); }

std::vector<std::string> split_names(const GeneratorConfig& c) {
  std::vector<std::string> names = {"train", "valid", "test"}, used;
  std::vector<std::string> all;
  if (c.random)
    for (const auto& s : c.random->splits) all.push_back(s.first);
  for (const auto& s : c.scenes) all.push_back(s.split);
  for (const auto& n : names)
    if (std::find(all.begin(), all.end(), n) != all.end()) used.push_back(n);
  for (const auto& n : all)
    if (std::find(used.begin(), used.end(), n) == used.end()) used.push_back(n);
  return used;
}

std::uint64_t scene_seed(std::uint64_t seed, const std::string& split, long index, int attempt) {
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a of the split name
  for (unsigned char ch : split) h = (h ^ ch) * 1099511628211ull;
  Rng rng(seed ^ h);
  rng.next();
  return rng.next() ^ (std::uint64_t(index) * 0x9E3779B97F4A7C15ull) ^ (std::uint64_t(attempt) << 48);
}

Scene sample_random_scene(const GeneratorConfig& c, std::uint64_t seed) {
  if (!c.random) throw std::invalid_argument(c.file + ": no 'random' recipe to sample a scene from");
  const RandomRecipe& rr = *c.random;
  Rng rng(seed);
  Scene s;
  s.dim = c.dim;
  s.domain = c.domain;
  s.walls = c.walls;
  for (int tries = 0;; ++tries) {
    s.fluids.clear();
    s.obstacles.clear();
    const long nfluid = rng.integer(rr.fluids[0], rr.fluids[1]);
    const long nobst = rng.integer(rr.obstacles[0], rr.obstacles[1]);
    for (long i = 0; i < nobst; ++i) s.obstacles.push_back(random_shape(rng, rr.obstacle_size, s, true));
    for (long i = 0; i < nfluid; ++i) s.fluids.push_back({random_shape(rng, rr.fluid_size, s, false), {}});
    const long n = long(sample_scene(s, c.solver.dx, c.solver.wall_layers).fluid.size()) / c.dim;
    if (n >= rr.min_particles) break;
    if (tries == 100)
      throw std::runtime_error(c.file + ": random recipe: no layout with at least " +
                               std::to_string(rr.min_particles) + " fluid particles in 100 draws");
  }
  const double g = rng.uniform(rr.gravity[0], rr.gravity[1]);
  if (c.dim == 1) {
    s.gravity[0] = rng.uniform(0, 1) < 0.5 ? -g : g;
  } else if (c.dim == 2) {
    const double phi = rng.uniform(0, 2 * kPi);
    s.gravity = {g * std::cos(phi), g * std::sin(phi), 0};
  } else {
    const double z = rng.uniform(-1, 1), phi = rng.uniform(0, 2 * kPi), rxy = std::sqrt(1 - z * z);
    s.gravity = {g * rxy * std::cos(phi), g * rxy * std::sin(phi), g * z};
  }
  return s;
}

}  // namespace dmcf::sph
