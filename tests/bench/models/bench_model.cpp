// ms per step of the DMCF model (random weights, no gradient) at the WaterRamps size (2304 fluid particles)
// and the WBC-SPH size (15000), median of repeated steps after warm-up. The scene is scene::tank: a block of
// fluid at the model's spacing radius()/2 in the corner of a square tank with 1200 wall samples.
// Built the same way from an older commit, it gives the before/after ratio in one run on a shared machine.
//
//   build/bin/bench_model [--threads N] [--steps S]
// The CPU-time column is the median over the timed and warm-up steps.
#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "bench/median_ms.h"
#include "config/config.h"
#include "models/model_file.h"
#include "scene/scene.h"

namespace {

// CPU time of all threads: on a loaded machine it tracks the work done better than wall time (with one thread
// it is that thread's work; with more it includes OpenMP's spin-waiting).
double process_cpu_ms() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * double(t.tv_sec) + 1e-6 * double(t.tv_nsec);
}

void bench(const char* config, int64_t n, int steps) {
  const auto c = dmcf::config::load_config(std::string(DMCF_SOURCE_DIR) + "/configs/" + config);
  const dmcf::ModelPtr model = dmcf::build_model(c);
  torch::NoGradGuard no_grad;
  const dmcf::SceneState s = dmcf::scene::tank(n, model->radius() / 2, 1, model->dt()).state(0, 1);
  std::vector<double> cpu;
  const double ms = dmcf::bench::median_ms(
      [&] {
        const double t0 = process_cpu_ms();
        model->step(s);
        cpu.push_back(process_cpu_ms() - t0);
      },
      steps);
  std::printf("| %s | %lld | %lld | %.1f | %.1f |\n", config, static_cast<long long>(n),
              static_cast<long long>(s.boundary.size(0)), ms, dmcf::bench::median(cpu));
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 2, steps = 5;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--threads") && i + 1 < argc)
      threads = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--steps") && i + 1 < argc)
      steps = std::max(1, std::atoi(argv[++i]));
    else {
      std::fprintf(stderr, "usage: bench_model [--threads N] [--steps S]\n");
      return 2;
    }
  }
  at::set_num_threads(threads);
  at::manual_seed(0);
  std::printf("DMCF step, random weights, %d threads, median of %d steps\n\n", threads, steps);
  std::printf("| config | fluid | boundary | ms per step | CPU ms per step |\n|---|---|---|---|---|\n");
  bench("water_ramps.yaml", 2304, steps);
  bench("wbc_sph.yaml", 15000, steps);
  return 0;
}
