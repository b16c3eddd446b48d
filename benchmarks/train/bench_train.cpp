// Training iterations per second (batch 2, window 5, no pre-rollout: forward and backward through 5 steps per
// sample, then Adam) for the WBC-SPH DMCF model at the WaterRamps size (2304 fluid particles) and the WBC-SPH
// size (15000), each with 1200 wall samples (scene::tank), median of repeated iterations after warm-up.
//
//   build/bin/bench_train [--threads N] [--iterations K]
#include <torch/optim/adam.h>
#include <torch/torch.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "median_ms.h"
#include "config/config.h"
#include "model_file/model_file.h"
#include "runtime/compute.h"
#include "scene/scene.h"
#include "train/trainer.h"

namespace {

void bench(const char* config, int64_t n, int iterations) {
  auto c = dmcf::config::load_config(std::string(DMCF_SOURCE_DIR) + "/configs/" + config);
  const dmcf::ModelPtr model = dmcf::build_model(c);
  const dmcf::scene::Scene s = dmcf::scene::tank(n, model->radius() / 2, 6, model->dt());
  torch::optim::Adam adam(model->parameters(), torch::optim::AdamOptions(1e-3).eps(1e-6));
  const dmcf::train::Sample sample{&s, 0, 0, 5};
  const std::vector<double> weights(5, 1.0);
  const double ms = dmcf::bench::median_ms(
      [&] {
        adam.zero_grad();
        for (int b = 0; b < 2; ++b)
          (dmcf::train::window_loss(*model, sample, weights, {}, c.train).loss / 2.0).backward();
        adam.step();
      },
      iterations);
  std::printf("| %s | %lld + %lld | %.0f | %.2f |\n", config, static_cast<long long>(n),
              static_cast<long long>(s.boundary.size(0)), ms, 1000 / ms);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 2, iterations = 3;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--threads") && i + 1 < argc)
      threads = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--iterations") && i + 1 < argc)
      iterations = std::max(1, std::atoi(argv[++i]));
    else {
      std::fprintf(stderr, "usage: bench_train [--threads N] [--iterations K]\n");
      return 2;
    }
  }
  dmcf::configure_compute(threads);
  std::printf("training, batch 2, window 5, %d threads\n\n| config | particles (fluid + walls) | ms/iteration | iterations/s |\n|---|---|---|---|\n", threads);
  bench("wbc_sph.yaml", 2304, iterations);
  bench("wbc_sph.yaml", 15000, iterations);
  return 0;
}
