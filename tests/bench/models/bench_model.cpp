// ms per step of the DMCF model (random weights) on a block of fluid in a walled box: the WaterRamps config
// with ~2.3k fluid particles and the WBC-SPH config with 15k, median of repeated steps after warm-up.
//
//   build/bin/bench_model [--threads N] [--steps S]
#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "bench/median_ms.h"
#include "config/config.h"
#include "models/model_file.h"

namespace {

// One layer of boundary samples on the walls of [0, size]^2 at `spacing`, normals pointing inwards.
std::pair<at::Tensor, at::Tensor> box_walls(double size, double spacing) {
  const int64_t n = static_cast<int64_t>(size / spacing);
  const at::Tensor t = at::arange(n).to(at::kFloat) * spacing, lo = at::zeros({n}), hi = at::full({n}, size);
  const at::Tensor points = at::cat({at::stack({t, lo}, 1), at::stack({t, hi}, 1), at::stack({lo, t}, 1),
                                     at::stack({hi, t}, 1)});
  const at::Tensor normals = at::cat({at::stack({lo, lo + 1}, 1), at::stack({lo, lo - 1}, 1),
                                      at::stack({lo + 1, lo}, 1), at::stack({lo - 1, lo}, 1)});
  return {points, normals};
}

void bench(const char* config, int64_t nx, int64_t ny, double spacing, int steps) {
  const auto c = dmcf::config::load_config(std::string(DMCF_SOURCE_DIR) + "/configs/" + config);
  dmcf::Dmcf model = dmcf::build_model(c);
  torch::NoGradGuard no_grad;
  const at::Tensor x =
      at::stack(at::meshgrid({at::arange(nx), at::arange(ny)}, "ij"), -1).reshape({-1, 2}).to(at::kFloat) * spacing +
      0.1;
  const at::Tensor v = at::randn(x.sizes()) * 0.1, g = at::tensor({0.0f, -9.81f});
  const auto [b, n] = box_walls(1.5, spacing / 2);
  const double ms = dmcf::bench::median_ms([&] { model->forward(x, v, g, b, n); }, steps);
  std::printf("| %s | %lld | %lld | %.1f |\n", config, static_cast<long long>(x.size(0)),
              static_cast<long long>(b.size(0)), ms);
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
  std::printf("| config | fluid | boundary | ms per step |\n|---|---|---|---|\n");
  bench("water_ramps.yaml", 48, 48, 0.01, steps);
  bench("wbc_sph.yaml", 125, 120, 0.01, steps);
  return 0;
}
