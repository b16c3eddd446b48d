// bench_sph [--frames F] [--sizes N,N,...]: a 2D dam break with the WBC-SPH recipe's settings (spacing 0.01,
// quintic kernel, c0 = 55 m/s, 3 wall layers, 2.5 ms frames): a water block 0.8 m high at the left of a
// tank twice its width, sized for N fluid particles. Times F frames after a few warm-up frames, while the
// water is in motion. Prints ms per frame, substeps per frame and particle-substeps per second per size.
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "sph/solver.h"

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

}  // namespace

int main(int argc, char** argv) {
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
      std::fprintf(stderr, "usage: bench_sph [--frames F] [--sizes N,N,...]\n");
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
