// ms per step of an exported DMCF model (TorchScript, torch::jit::load) against the native step in the same
// run: the WaterRamps config with random weights on bench_model's scene (48 x 48 fluid particles at 0.01 in
// a walled box [0, 1.5]^2, one layer of boundary samples at 0.005), median of repeated steps after three
// warm-up steps, the two steps interleaved.
//
//   build/bin/bench_export [--threads N] [--steps S]
#include <ATen/Parallel.h>
#include <torch/script.h>
#include <torch/torch.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include "median_ms.h"
#include "config/config.h"
#include "export/export.h"
#include "model_file/model_file.h"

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

}  // namespace

int main(int argc, char** argv) {
  int threads = 2, steps = 10;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--threads") && i + 1 < argc)
      threads = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--steps") && i + 1 < argc)
      steps = std::max(1, std::atoi(argv[++i]));
    else {
      std::fprintf(stderr, "usage: bench_export [--threads N] [--steps S]\n");
      return 2;
    }
  }
  at::set_num_threads(threads);
  at::manual_seed(0);
  const auto config = dmcf::config::load_config(std::string(DMCF_SOURCE_DIR) + "/configs/water_ramps.yaml");
  const dmcf::LoadedModel native{config, dmcf::build_model(config)};
  const std::string path =
      (std::filesystem::temp_directory_path() / ("bench_export-" + std::to_string(::getpid()) + ".pt")).string();
  dmcf::export_torchscript(native, path);
  torch::jit::Module exported = torch::jit::load(path);
  std::filesystem::remove(path);

  torch::NoGradGuard no_grad;
  const int64_t nx = 48, ny = 48;
  const at::Tensor x =
      at::stack(at::meshgrid({at::arange(nx), at::arange(ny)}, "ij"), -1).reshape({-1, 2}).to(at::kFloat) * 0.01 +
      0.1;
  const at::Tensor v = at::randn(x.sizes()) * 0.1, g = at::tensor({0.0f, -9.81f});
  const auto [b, n] = box_walls(1.5, 0.005);
  const std::vector<c10::IValue> inputs = {x, v, b, n, g};

  // Interleaved, so that load from other processes on a shared machine affects both alike.
  std::vector<double> native_t, script_t;
  const auto time_ms = [](const std::function<void()>& fn) {
    const auto a = std::chrono::steady_clock::now();
    fn();
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a).count();
  };
  for (int i = -3; i < steps; ++i) {
    const double tn = time_ms([&] { native.model->step({x, v, {}, g, b, n}); });
    const double ts = time_ms([&] { exported.forward(inputs); });
    if (i >= 0) native_t.push_back(tn), script_t.push_back(ts);
  }
  const double native_ms = dmcf::bench::median(native_t), script_ms = dmcf::bench::median(script_t);
  const auto out = exported.forward(inputs).toTuple();
  const at::Tensor ref = native.model->step({x, v, {}, g, b, n}).positions;
  const double diff = (out->elements()[0].toTensor() - ref).abs().max().item<double>() / ref.abs().max().item<double>();
  std::printf("DMCF step (water_ramps.yaml, random weights), %lld fluid + %lld boundary, %d threads, median of %d\n",
              static_cast<long long>(x.size(0)), static_cast<long long>(b.size(0)), threads, steps);
  std::printf("| native | TorchScript | ratio | relative difference |\n|---|---|---|---|\n");
  std::printf("| %.2f ms | %.2f ms | %.3f | %.1e |\n", native_ms, script_ms, script_ms / native_ms, diff);
  return 0;
}
