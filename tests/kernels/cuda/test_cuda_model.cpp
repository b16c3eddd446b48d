// A DMCF step (the WBC-SPH model, random weights) on the GPU against the same step on the CPU, model files
// moved between the two, and the exported TorchScript step on the GPU. Without a CUDA device the cases warn and return.
#include <ATen/ATen.h>
#include <catch2/catch.hpp>
#include <torch/script.h>
#include <torch/torch.h>

#include <cstdio>

#include "config/config.h"
#include "export/export.h"
#include "kernels/cuda/cuda_test_util.h"
#include "models/dmcf.h"
#include "model_file/model_file.h"
#include "kernels/kernels_test_util.h"

using dmcf::test::gpu;

TEST_CASE("cuda DMCF: a model step on the GPU agrees with the CPU to 1e-4", "[cuda]") {
  DMCF_REQUIRE_CUDA();
  at::manual_seed(9);
  dmcf::DmcfOptions o;  // the WBC-SPH model
  o.out_scale = {1, 1, 0};  // O(1) corrections, so that the relative comparison sees them
  dmcf::Dmcf model(o);
  torch::NoGradGuard no_grad;
  // A jittered block of fluid above a floor of boundary samples (normals +y).
  const at::Tensor g = at::stack(at::meshgrid({at::arange(24), at::arange(16)}, "ij"), -1).reshape({-1, 2}).to(at::kFloat);
  const at::Tensor x = g * 0.005 + at::tensor({0.3f, 0.1f}) + (at::rand(g.sizes()) - 0.5) * 0.001;
  const at::Tensor v = at::randn(x.sizes()) * 0.1;
  const at::Tensor floor_x = at::arange(40).to(at::kFloat) * 0.005 + 0.29;
  const at::Tensor b = at::stack({floor_x, at::full({40}, 0.095)}, 1);
  const at::Tensor n = at::stack({at::zeros({40}), at::ones({40})}, 1);
  const at::Tensor gravity = at::tensor({0.3f, -9.81f});
  const dmcf::StepResult want = model->forward(x, v, gravity, b, n);
  model->to(at::kCUDA);
  const dmcf::StepResult got = model->forward(gpu(x), gpu(v), gpu(gravity), gpu(b), gpu(n));
  REQUIRE(got.positions.is_cuda());
  DMCF_CHECK_CLOSE(got.corrections.cpu(), want.corrections, 1e-4);
  DMCF_CHECK_CLOSE(got.positions.cpu(), want.positions, 1e-4);
  DMCF_CHECK_CLOSE(got.velocities.cpu(), want.velocities, 1e-4);
  CHECK(at::equal(got.fluid_neighbors.cpu(), want.fluid_neighbors));
}

TEST_CASE("cuda model files are device-independent: written from the GPU, read on the CPU, and back", "[cuda]") {
  DMCF_REQUIRE_CUDA();
  torch::manual_seed(3);
  const dmcf::config::Config c = dmcf::config::load_config(DMCF_SOURCE_DIR "/configs/demo.yaml");
  const dmcf::ModelPtr model = dmcf::build_model(c);
  model->to(at::kCUDA);
  const std::string from_gpu = "test_cuda_model_gpu.pt", from_cpu = "test_cuda_model_cpu.pt";
  dmcf::save_model(from_gpu, c, *model);
  const dmcf::LoadedModel on_cpu = dmcf::load_model(from_gpu, at::kCPU);
  dmcf::save_model(from_cpu, c, *on_cpu.model);
  const dmcf::LoadedModel on_gpu = dmcf::load_model(from_cpu, at::kCUDA);
  for (const auto& p : model->named_parameters()) {
    const at::Tensor cpu = on_cpu.model->named_parameters()[p.key()], back = on_gpu.model->named_parameters()[p.key()];
    CHECK(cpu.is_cpu());
    CHECK(back.is_cuda());
    CHECK(at::equal(cpu, p.value().cpu()));
    CHECK(at::equal(back.cpu(), cpu));
  }
  std::remove(from_gpu.c_str());
  std::remove(from_cpu.c_str());
}

TEST_CASE("cuda export: the TorchScript step runs on the GPU with its module moved there, as on the CPU", "[cuda]") {
  DMCF_REQUIRE_CUDA();
  torch::manual_seed(4);
  const dmcf::config::Config c = dmcf::config::load_config(DMCF_SOURCE_DIR "/configs/demo.yaml");
  const dmcf::ModelPtr model = dmcf::build_model(c);
  const std::string file = "test_cuda_model_export.pt";
  dmcf::export_torchscript({c, model}, file);
  torch::jit::Module cpu = torch::jit::load(file), gpu_step = torch::jit::load(file, at::kCUDA);
  std::remove(file.c_str());
  // A small 2D block above a floor (the demo model is 2D, spacing 0.01).
  const at::Tensor g = at::stack(at::meshgrid({at::arange(12), at::arange(8)}, "ij"), -1).reshape({-1, 2}).to(at::kFloat);
  const at::Tensor x = g * 0.01 + at::tensor({0.3f, 0.1f}), v = at::randn(x.sizes()) * 0.1;
  const at::Tensor b = at::stack({at::arange(40).to(at::kFloat) * 0.01 + 0.25, at::full({40}, 0.09)}, 1);
  const at::Tensor n = at::stack({at::zeros({40}), at::ones({40})}, 1), gravity = at::tensor({0.0f, -9.81f});
  torch::NoGradGuard no_grad;
  const auto want = cpu.forward({x, v, b, n, gravity}).toTuple();
  const auto got = gpu_step.forward({gpu(x), gpu(v), gpu(b), gpu(n), gpu(gravity)}).toTuple();
  const at::Tensor xg = got->elements()[0].toTensor();
  REQUIRE(xg.is_cuda());
  const at::Tensor xc = want->elements()[0].toTensor();
  DMCF_CHECK_CLOSE(xg.cpu(), xc, 1e-4);
  DMCF_CHECK_CLOSE(got->elements()[1].toTensor().cpu(), want->elements()[1].toTensor(), 1e-4);
}
