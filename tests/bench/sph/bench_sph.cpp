// bench_sph [--frames F] [--sizes N,N,...]: a 2D dam break with the WBC-SPH recipe's settings (spacing 0.01,
// quintic kernel, c0 = 55 m/s, 3 wall layers, 2.5 ms frames): a water block 0.8 m high at the left of a
// tank twice its width, sized for N fluid particles. Times F frames after a few warm-up frames, while the
// water is in motion. Prints ms per frame, substeps per frame and particle-substeps per second per size.
// bench_sph --validate: the validation of sph.md 3 at the full sizes of configs/data (the tests run coarser
// ones): the hydrostatic tanks after their frames, and the dam break front against Koshizuka & Oka.
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "sph/config.h"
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


void hydrostatic(const char* file, double H) {
  const GeneratorConfig c = load_config(config_path(file));
  Simulation sim(c.scenes[0].scene, c.solver);
  const double top0 = max_coordinate(sim.positions(), 2, 1), g = 9.81;
  for (long f = 1; f < c.frames; ++f) sim.advance(c.frame_dt);
  const auto x = sim.positions();
  const double error = hydrostatic_pressure_error(sim, c.solver.rho0, g, H);
  const Diagnostics d = sim.diagnostics();
  std::printf("%s (%zu particles, t = %.2f s): pressure L2 error %.4f (limit 0.03), max speed %.2e m/s (limit "
              "%.2e), surface moved %.1e m (limit %.4f), %ld in walls\n",
              file, sim.fluid_count(), d.time, error, d.max_speed, 0.01 * std::sqrt(g * H),
              max_coordinate(x, 2, 1) - top0, 0.5 * c.solver.dx, d.in_solid);
}

void dam_break() {
  const GeneratorConfig c = load_config(config_path("dam_break_2d.yaml"));
  Simulation sim(c.scenes[0].scene, c.solver);
  const double a = 0.2, dx = c.solver.dx, tscale = std::sqrt(2 * 9.81 / a);
  std::vector<double> T{0}, Z{(max_coordinate(sim.positions(), 2, 0) + 0.5 * dx) / a};
  while (T.back() < 3.1) {
    sim.advance(c.frame_dt);
    T.push_back(sim.time() * tscale);
    Z.push_back((max_coordinate(sim.positions(), 2, 0) + 0.5 * dx) / a);
  }
  std::printf("dam_break_2d.yaml (%zu particles): front Z = x/a against Koshizuka & Oka\n", sim.fluid_count());
  const double experiment[][2] = {{0.381, 1.111}, {0.769, 1.252}, {1.153, 1.505}, {1.537, 1.892}, {1.935, 2.241},
                                  {2.323, 2.615}, {2.719, 3.003}, {3.096, 3.624}};
  for (const auto& e : experiment) {
    std::size_t i = 1;
    while (T[i] < e[0]) ++i;
    const double z = Z[i - 1] + (e[0] - T[i - 1]) / (T[i] - T[i - 1]) * (Z[i] - Z[i - 1]);
    std::printf("  T %.3f  Z %.3f  experiment %.3f  %+5.1f%%\n", e[0], z, e[1], 100 * (z / e[1] - 1));
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && std::string(argv[1]) == "--validate") {
    hydrostatic("hydrostatic_10cm.yaml", 0.1);
    hydrostatic("hydrostatic_25cm.yaml", 0.25);
    dam_break();
    return 0;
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
