// bench_sph [--frames F] [--sizes N,N,...]: a 2D dam break with the WBC-SPH recipe's settings (spacing 0.01,
// quintic kernel, c0 = 55 m/s, 3 wall layers, 2.5 ms frames): a water block 0.8 m high at the left of a
// tank twice its width, sized for N fluid particles. Times F frames after a few warm-up frames, while the
// water is in motion. Prints ms per frame, substeps per frame and particle-substeps per second per size.
// bench_sph --validate: the validation of sph.md 3 on the scenes of configs/data, run as `dmcf generate` runs
// them (every frame checked against the config's limits; the tests run coarser ones): the hydrostatic tanks
// after their frames, the dam break front against Koshizuka & Oka, the momentum of the drops without gravity.
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "sph/config.h"
#include "sph/generate.h"
#include "sph/solver.h"
#include "sph/validation.h"

using namespace dmcf::sph;

namespace {

struct Result {
  std::size_t particles, walls;
  int substeps;
  double ms_per_frame;
};

Result run(long target, int frames) {
  const double dx = 0.01, height = 0.8;
  const long columns = std::max(1L, std::lround(double(target) / (height / dx)));
  Scene s;
  s.dim = 2;
  s.domain = {{{0, 2 * double(columns) * dx}, {0, 1}, {0, 0}}};
  s.gravity = {0, -9.81, 0};
  const double w = double(columns) * dx;
  s.fluids.push_back({Shape{Shape::Kind::box, {0.5 * w, 0.5 * height, 0}, {0.5 * w, 0.5 * height, 0}}, {}});
  SolverParams p;  // the recipe's defaults
  Simulation sim(s, p);
  for (int f = 0; f < 4; ++f) sim.advance(0.0025);
  const auto t0 = std::chrono::steady_clock::now();
  for (int f = 0; f < frames; ++f) sim.advance(0.0025);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {sim.fluid_count(), sim.setup().wall.size() / 2, sim.diagnostics().substeps, 1e3 * secs / frames};
}

std::string config_path(const char* name) { return std::string(DMCF_SOURCE_DIR) + "/configs/data/" + name; }

const Scene& scene_named(const GeneratorConfig& c, const std::string& name) {
  for (const FixedScene& f : c.scenes)
    if (f.scene.name == name) return f.scene;
  throw std::runtime_error(c.file + ": no scene '" + name + "'");
}

// Runs a config's scene as `dmcf generate` does (every frame checked against the config's limits), calling
// `measure` after every frame; prints the outcome. False when the scene failed.
bool generate(const char* file, const GeneratorConfig& c, const Scene& scene, const FrameFn& measure) {
  dmcf::data::Trajectory t;
  const SceneOutcome res = run_scene(scene, c, 0, t, measure);
  const std::string outcome =
      res.ok ? "passed" : "failed at frame " + std::to_string(res.failed_frame) + ": " + res.reason;
  std::printf("%s, scene %s (%lld particles, %ld frames): max density error %.4f (limit %.2f), %s\n", file,
              scene.name.c_str(), static_cast<long long>(t.particles), c.frames, res.max_density_error,
              c.limits.max_density_error, outcome.c_str());
  return res.ok;
}

bool hydrostatic(const char* file, double H) {
  const GeneratorConfig c = load_config(config_path(file));
  const Scene& scene = c.scenes.at(0).scene;
  const double top0 = max_coordinate(sample_scene(scene, c.solver.dx, c.solver.wall_layers).fluid, 2, 1), g = 9.81;
  double error = 0, top = 0;
  Diagnostics d;
  const bool ok = generate(file, c, scene, [&](long f, long frames, const Simulation& sim) {
    if (f + 1 < frames) return;
    error = hydrostatic_pressure_error(sim, c.solver.rho0, g, H);
    top = max_coordinate(sim.positions(), 2, 1);
    d = sim.diagnostics();
  });
  std::printf("  at t = %.2f s: pressure L2 error %.4f (limit 0.03), max speed %.2e m/s (limit %.2e), surface moved "
              "%.1e m (limit %.4f), %ld in walls\n",
              d.time, error, d.max_speed, 0.01 * std::sqrt(g * H), top - top0, 0.5 * c.solver.dx, d.in_solid);
  return ok;
}

bool dam_break() {
  const char* file = "dam_break_2d.yaml";
  const GeneratorConfig c = load_config(config_path(file));
  const Scene& scene = c.scenes.at(0).scene;
  const double a = 0.2, dx = c.solver.dx, tscale = std::sqrt(2 * 9.81 / a);
  const double front0 = max_coordinate(sample_scene(scene, dx, c.solver.wall_layers).fluid, 2, 0);
  std::vector<double> T{0}, Z{(front0 + 0.5 * dx) / a};
  const bool ok = generate(file, c, scene, [&](long, long, const Simulation& sim) {
    T.push_back(sim.time() * tscale);
    Z.push_back((max_coordinate(sim.positions(), 2, 0) + 0.5 * dx) / a);
  });
  std::printf("  front Z = x/a against Koshizuka & Oka\n");
  const double experiment[][2] = {{0.381, 1.111}, {0.769, 1.252}, {1.153, 1.505}, {1.537, 1.892}, {1.935, 2.241},
                                  {2.323, 2.615}, {2.719, 3.003}, {3.096, 3.624}};
  for (const auto& e : experiment) {
    std::size_t i = 1;
    while (i < T.size() && T[i] < e[0]) ++i;
    if (i == T.size()) break;
    const double z = Z[i - 1] + (e[0] - T[i - 1]) / (T[i] - T[i - 1]) * (Z[i] - Z[i - 1]);
    std::printf("  T %.3f  Z %.3f  experiment %.3f  %+5.1f%%\n", e[0], z, e[1], 100 * (z / e[1] - 1));
  }
  return ok;
}

// The largest change of total momentum sum m v over the run, relative to sum m |v| at the start (the shipped
// drops collide head-on with zero total momentum).
bool drops_momentum() {
  const char* file = "drops.yaml";
  const GeneratorConfig c = load_config(config_path(file));
  const Scene& scene = scene_named(c, "drops_no_gravity");
  const ParticleSetup setup = sample_scene(scene, c.solver.dx, c.solver.wall_layers);
  const double m = c.solver.rho0 * c.solver.dx * c.solver.dx;
  Vec3 p0{};
  double scale = 0;
  for (std::size_t i = 0; i < setup.fluid_velocity.size(); i += 2) {
    p0[0] += m * setup.fluid_velocity[i];
    p0[1] += m * setup.fluid_velocity[i + 1];
    scale += m * std::hypot(setup.fluid_velocity[i], setup.fluid_velocity[i + 1]);
  }
  double worst = 0;
  const bool ok = generate(file, c, scene, [&](long, long, const Simulation& sim) {
    const Vec3 p = sim.momentum();
    worst = std::max(worst, std::hypot(p[0] - p0[0], p[1] - p0[1]) / scale);
  });
  std::printf("  total momentum changed by at most %.1e of sum m |v|\n", worst);
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && std::string(argv[1]) == "--validate") {
    bool ok = hydrostatic("hydrostatic_10cm.yaml", 0.1);
    ok = hydrostatic("hydrostatic_25cm.yaml", 0.25) && ok;
    ok = dam_break() && ok;
    ok = drops_momentum() && ok;
    return ok ? 0 : 1;
  }
  int frames = 20;
  std::vector<long> sizes = {2000, 5000, 15000, 30000, 60000};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--frames" && i + 1 < argc) {
      frames = std::atoi(argv[++i]);
    } else if (a == "--sizes" && i + 1 < argc) {
      sizes.clear();
      std::stringstream ss(argv[++i]);
      for (std::string item; std::getline(ss, item, ',');) sizes.push_back(std::atol(item.c_str()));
    } else {
      std::fprintf(stderr, "usage: bench_sph [--frames F] [--sizes N,N,...] | --validate\n");
      return 2;
    }
  }
  std::printf("threads %d, %d frames of 2.5 ms per size\n", omp_get_max_threads(), frames);
  std::printf("%10s %8s %9s %12s %22s\n", "fluid", "walls", "substeps", "ms/frame", "particle-substeps/s");
  for (long n : sizes) {
    const Result r = run(n, frames);
    std::printf("%10zu %8zu %9d %12.1f %22.3g\n", r.particles, r.walls, r.substeps, r.ms_per_frame,
                double(r.particles) * r.substeps / (r.ms_per_frame * 1e-3));
    std::fflush(stdout);
  }
  return 0;
}
