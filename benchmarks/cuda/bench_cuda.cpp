// GPU figures for the model, on the current CUDA device, float32, median of repeated runs after
// warm-up, each run ended by a device synchronisation (the operators: bench_cuda_ops):
//  - ms per DMCF forward step (random weights, no gradient) on scene::tank at the WaterRamps size (2304 fluid
//    particles, configs/water_ramps.yaml) and the WBC-SPH size (15000, configs/wbc_sph.yaml), as bench_model;
//  - ms per training iteration (batch 2, window 5, Adam) at the WBC-SPH size, as bench_train.
//
//   build/bin/bench_cuda [--steps S] [--iterations K]
// Exits 2 without a CUDA device.
#include <torch/cuda.h>
#include <torch/optim/adam.h>
#include <torch/torch.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "cuda/gpu_timing.h"
#include "config/config.h"
#include "model_file/model_file.h"
#include "scene/scene.h"
#include "train/trainer.h"

namespace {

using dmcf::bench::gpu_ms;

dmcf::config::Config config_of(const char* name) {
  return dmcf::config::load_config(std::string(DMCF_SOURCE_DIR) + "/configs/" + name);
}

void bench_forward(const char* config, int64_t n, int steps) {
  const dmcf::ModelPtr model = dmcf::build_model(config_of(config));
  model->to(at::kCUDA);
  torch::NoGradGuard no_grad;
  const dmcf::SceneState s = dmcf::on_device(dmcf::scene::tank(n, model->radius() / 2, 1, model->dt()).state(0, 1), at::kCUDA);
  const double ms = gpu_ms([&] { model->step(s); }, steps);
  std::printf("| DMCF forward, %s | %lld + %lld | %.3f ms/frame |\n", config, static_cast<long long>(n),
              static_cast<long long>(s.boundary.size(0)), ms);
  std::fflush(stdout);
}

void bench_training(const char* config, int64_t n, int iterations) {
  const auto c = config_of(config);
  const dmcf::ModelPtr model = dmcf::build_model(c);
  model->to(at::kCUDA);
  // The scene stays on the CPU: window_loss moves each sample to the model's device, as `dmcf train` does.
  const dmcf::scene::Scene s = dmcf::scene::tank(n, model->radius() / 2, 6, model->dt());
  torch::optim::Adam adam(model->parameters(), torch::optim::AdamOptions(1e-3).eps(1e-6));
  const dmcf::train::Sample sample{&s, 0, 0, 5};
  const std::vector<double> weights(5, 1.0);
  const double ms = gpu_ms(
      [&] {
        adam.zero_grad();
        for (int b = 0; b < 2; ++b)
          (dmcf::train::window_loss(*model, sample, weights, {}, c.train).loss / 2.0).backward();
        adam.step();
      },
      iterations);
  std::printf("| training iteration (batch 2, window 5), %s | %lld + %lld | %.1f ms/iteration |\n", config,
              static_cast<long long>(n), static_cast<long long>(s.boundary.size(0)), ms);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  int steps = 20, iterations = 5;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--steps") && i + 1 < argc)
      steps = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--iterations") && i + 1 < argc)
      iterations = std::max(1, std::atoi(argv[++i]));
    else {
      std::fprintf(stderr, "usage: bench_cuda [--steps S] [--iterations K]\n");
      return 2;
    }
  }
  if (!torch::cuda::is_available()) {
    std::fprintf(stderr, "bench_cuda: no CUDA device\n");
    return 2;
  }
  at::manual_seed(0);
  std::printf("DMCF on the GPU, float32, random weights, median of repeated runs after warm-up (device synchronised)\n\n");
  std::printf("| what | particles (fluid + walls) | time |\n|---|---|---|\n");
  bench_forward("water_ramps.yaml", 2304, steps);
  bench_forward("wbc_sph.yaml", 15000, steps);
  bench_training("wbc_sph.yaml", 15000, iterations);
  return 0;
}
