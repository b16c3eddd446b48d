// The baselines (cconv, pointnet, gns): built from the shipped configs with parameter counts computed by
// hand from the layer shapes, one step on a tiny scene (shapes, finite values, the fluid-neighbour counts),
// the integration formulas with a zeroed output layer, gradients to every parameter, CConv's lack of
// momentum conservation next to DMCF's, model files, and the config errors of the model section.
#include <ATen/ATen.h>
#include <catch2/catch.hpp>
#include <torch/torch.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "config/config.h"
#include "models/cconv.h"
#include "models/dmcf.h"
#include "models/gns.h"
#include "model_file/model_file.h"
#include "models/pointnet.h"

namespace {

constexpr double kDt = 0.0025;

dmcf::config::Config shipped(const std::string& name) {
  return dmcf::config::load_config(std::string(DMCF_SOURCE_DIR) + "/configs/" + name + ".yaml");
}

int64_t parameter_count(torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

// Parameters of Linear(in, out) and of a CConv with `cells` kernel cells, both with bias.
int64_t dense_params(int64_t in, int64_t out) { return in * out + out; }
int64_t conv_params(int64_t cells, int64_t in, int64_t out) { return cells * in * out + out; }

// CConv: conv0_fluid [1, v] (4), conv0_obstacle (normals, 3), dense0 (4), then conv/dense pairs 96-64-64-3.
int64_t cconv_count(int64_t cells) {
  int64_t n = conv_params(cells, 4, 32) + conv_params(cells, 3, 32) + dense_params(4, 32);
  const int64_t widths[] = {96, 64, 64, 3};
  for (int l = 0; l < 3; ++l)
    n += conv_params(cells, widths[l], widths[l + 1]) + dense_params(widths[l], widths[l + 1]);
  return n;
}

// An MLP in -> 128 -> 128 -> out with an optional LayerNorm (weight and bias).
int64_t mlp_params(int64_t in, int64_t out, bool layer_norm) {
  return dense_params(in, 128) + dense_params(128, 128) + dense_params(128, out) + (layer_norm ? 2 * out : 0);
}

// A jittered block of nx x ny particles at spacing dx from (x0, y0) ([n, 2]).
at::Tensor fluid_block(int64_t nx, int64_t ny, double dx, double x0, double y0) {
  const at::Tensor g =
      at::stack(at::meshgrid({at::arange(nx), at::arange(ny)}, "ij"), -1).reshape({-1, 2}).to(at::kFloat);
  return g * dx + at::tensor({x0, y0}, at::kFloat) + (at::rand(g.sizes()) - 0.5) * (0.2 * dx);
}

// A 6x6 block above a floor of boundary samples (normals +y), gravity slightly tilted; `previous` holds the
// 5 earlier frames of a uniform motion with some noise (for gns).
dmcf::SceneState tiny_scene() {
  dmcf::SceneState s;
  s.positions = fluid_block(6, 6, 0.01, 0.3, 0.11);
  s.velocities = at::randn(s.positions.sizes()) * 0.1;
  s.gravity = at::tensor({0.5f, -9.81f});
  const at::Tensor fx = at::arange(10).to(at::kFloat) * 0.01 + 0.28;
  s.boundary = at::stack({fx, at::full({10}, 0.1)}, 1);
  s.boundary_normals = at::stack({at::zeros({10}), at::ones({10})}, 1);
  std::vector<at::Tensor> frames;
  for (int k = 5; k >= 1; --k)
    frames.push_back(s.positions - k * kDt * s.velocities + at::randn(s.positions.sizes()) * 1e-5);
  s.previous = at::stack(frames, 0);
  return s;
}

// Fluid neighbours of each point within r, itself included, by brute force.
at::Tensor brute_neighbors(const at::Tensor& x, double r) {
  return (at::cdist(x.to(at::kDouble), x.to(at::kDouble)) <= r).sum(1).to(at::kLong);
}

void zero_parameters(torch::nn::Module& m, const std::vector<std::string>& names) {
  torch::NoGradGuard no_grad;
  auto params = m.named_parameters();
  for (const auto& name : names) {
    REQUIRE(params.contains(name));
    params[name].zero_();
  }
}

void check_step(dmcf::StepModel& model, const dmcf::SceneState& s) {
  const dmcf::StepResult r = model.step(s);
  REQUIRE(r.positions.sizes() == s.positions.sizes());
  REQUIRE(r.velocities.sizes() == s.positions.sizes());
  REQUIRE(r.fluid_neighbors.sizes() == at::IntArrayRef{s.positions.size(0)});
  CHECK(r.fluid_neighbors.scalar_type() == at::kLong);
  CHECK(at::isfinite(r.positions).all().item<bool>());
  CHECK(at::isfinite(r.velocities).all().item<bool>());
  CHECK(at::allclose(r.velocities, (r.positions - s.positions) / model.dt(), 1e-3, 1e-3));
  CHECK_FALSE(r.corrections.defined());
}

}  // namespace

TEST_CASE("Baselines: the shipped configs build with the parameter counts of their layer shapes", "[train]") {
  auto cconv = dmcf::build_model(shipped("cconv_wbc_sph"));
  CHECK(dynamic_cast<dmcf::CconvImpl*>(cconv.get()) != nullptr);
  CHECK(parameter_count(*cconv) == cconv_count(16));  // 2D: kernel 1x4x4
  CHECK(cconv_count(16) == 181414);                   // the paper's 0.18M
  CHECK(parameter_count(*dmcf::build_model(shipped("cconv_demo"))) == cconv_count(16));
  dmcf::CconvOptions o3;
  o3.dim = 3;
  o3.kernel_size = {4, 4, 4};
  dmcf::Cconv cconv3(o3);
  CHECK(parameter_count(*cconv3) == cconv_count(64));

  // PointNet: edge input [offset (3), fluid, boundary, v* (3), normal (3), g (3)] = 14, then 64-128x4-3.
  auto pointnet = dmcf::build_model(shipped("pointnet_wbc_sph"));
  const int64_t widths[] = {14, 64, 128, 128, 128, 128, 3};
  int64_t pointnet_count = 0;
  for (int l = 0; l < 6; ++l) pointnet_count += dense_params(widths[l], widths[l + 1]);
  CHECK(parameter_count(*pointnet) == pointnet_count);

  // GNS 2D with bounds: node input 5 x 2 velocities + 4 bound distances + 16 embedding; edge input 2 + 1;
  // 10 steps of edge (3 x 128 in) and node (2 x 128 in) MLPs; the decoder (no LayerNorm) writes 2; 2 x 16
  // type embeddings.
  auto gns = dmcf::build_model(shipped("gns_wbc_sph"));
  CHECK(gns->input_frames() == 6);
  const int64_t gns_count = mlp_params(30, 128, true) + mlp_params(3, 128, true) +
                            10 * (mlp_params(384, 128, true) + mlp_params(256, 128, true)) + mlp_params(128, 2, false) +
                            2 * 16;
  CHECK(parameter_count(*gns) == gns_count);
  CHECK(gns_count == 1591714);  // the paper's 1.59M
}

TEST_CASE("Baselines: one step on a tiny scene, with and without boundary samples", "[train]") {
  at::manual_seed(3);
  const dmcf::SceneState s = tiny_scene();
  dmcf::SceneState no_walls = s;
  no_walls.boundary = at::zeros({0, 2});
  no_walls.boundary_normals = at::zeros({0, 2});
  torch::NoGradGuard no_grad;
  for (const char* name : {"cconv_wbc_sph", "pointnet_wbc_sph", "gns_wbc_sph"}) {
    INFO(name);
    auto model = dmcf::build_model(shipped(name));
    check_step(*model, s);
    check_step(*model, no_walls);
  }

  // The fluid-neighbour counts (self included) against brute force: cconv and pointnet count at the
  // advected positions, gns at x_t.
  dmcf::CconvOptions co;
  dmcf::Cconv cconv(co);
  const at::Tensor g = s.gravity.view({1, 2});
  const at::Tensor x_trapezoid = s.positions + kDt * s.velocities + 0.5 * kDt * kDt * g;
  CHECK(at::equal(cconv->step(s).fluid_neighbors, brute_neighbors(x_trapezoid, co.radius)));
  dmcf::PointnetOptions po;
  dmcf::Pointnet pointnet(po);
  const at::Tensor x_euler = s.positions + kDt * s.velocities + kDt * kDt * g;
  CHECK(at::equal(pointnet->step(s).fluid_neighbors, brute_neighbors(x_euler, po.radius)));
  dmcf::GnsOptions go;
  dmcf::Gns gns(go);
  CHECK(at::equal(gns->step(s).fluid_neighbors, brute_neighbors(s.positions, go.connectivity_radius)));

  dmcf::SceneState short_history = s;
  short_history.previous = s.previous.slice(0, 1);
  CHECK_THROWS_WITH(gns->step(short_history), Catch::Contains("state.previous: expected the 5 earlier frames"));
}

TEST_CASE("Baselines: a 3D cconv and a 3D pointnet step", "[train]") {
  at::manual_seed(4);
  dmcf::SceneState s;
  s.positions = at::rand({40, 3}) * 0.05;
  s.velocities = at::randn({40, 3}) * 0.1;
  s.gravity = at::tensor({0.0f, -9.81f, 0.0f});
  s.boundary = at::rand({30, 3}) * 0.05 - at::tensor({0.0f, 0.03f, 0.0f});
  s.boundary_normals = at::tensor({0.0f, 1.0f, 0.0f}).expand({30, 3}).contiguous();
  torch::NoGradGuard no_grad;
  dmcf::CconvOptions co;
  co.dim = 3;
  co.kernel_size = {4, 4, 4};
  dmcf::Cconv cconv(co);
  check_step(*cconv, s);
  dmcf::PointnetOptions po;
  po.dim = 3;
  dmcf::Pointnet pointnet(po);
  check_step(*pointnet, s);
}

TEST_CASE("CConv: with a zero output layer the step is the trapezoidal advection", "[train]") {
  at::manual_seed(5);
  const dmcf::SceneState s = tiny_scene();
  dmcf::Cconv model(dmcf::CconvOptions{});
  zero_parameters(*model, {"conv3.kernel", "conv3.bias", "dense3.weight", "dense3.bias"});
  torch::NoGradGuard no_grad;
  const dmcf::StepResult r = model->step(s);
  // v* = v + dt g; x' = x + dt (v + v*) / 2; v' = (x' - x) / dt.
  const at::Tensor v_star = s.velocities + kDt * s.gravity.view({1, 2});
  const at::Tensor x_new = s.positions + kDt * (s.velocities + v_star) / 2;
  CHECK(at::allclose(r.positions, x_new, 0, 1e-7));
  CHECK(at::allclose(r.velocities, s.velocities + 0.5 * kDt * s.gravity.view({1, 2}), 0, 1e-3));
}

TEST_CASE("GNS: with a zero decoder output the step is x_t + (x_t - x_{t-1}) + acc_mean", "[train]") {
  at::manual_seed(6);
  const dmcf::SceneState s = tiny_scene();
  const at::Tensor constant_velocity = 2 * s.positions - s.previous[4];
  dmcf::GnsOptions o;
  o.vel_std = {1e-3, 2e-3};
  o.acc_std = {1e-4, 1e-4};
  o.bounds = {{0, 1}, {0, 1}};
  dmcf::Gns model(o);
  zero_parameters(*model, {"decoder.4.weight", "decoder.4.bias"});
  torch::NoGradGuard no_grad;
  const dmcf::StepResult r = model->step(s);
  CHECK(at::allclose(r.positions, constant_velocity, 0, 1e-7));
  CHECK(at::allclose(r.velocities, (s.positions - s.previous[4]) / kDt, 0, 1e-3));

  o.acc_mean = {1e-4, -2e-4};
  dmcf::Gns shifted(o);
  zero_parameters(*shifted, {"decoder.4.weight", "decoder.4.bias"});
  CHECK(at::allclose(shifted->step(s).positions, constant_velocity + at::tensor({1e-4f, -2e-4f}), 0, 1e-7));
}

TEST_CASE("Baselines: a model file restores the model and its step", "[train]") {
  at::manual_seed(9);
  const dmcf::SceneState s = tiny_scene();
  torch::NoGradGuard no_grad;
  for (const char* name : {"cconv_wbc_sph", "pointnet_wbc_sph", "gns_wbc_sph"}) {
    INFO(name);
    const dmcf::config::Config c = shipped(name);
    auto model = dmcf::build_model(c);
    const std::string path = std::string(std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "/tmp") + "/dmcf-baseline-" +
                             name + "-" + std::to_string(::getpid()) + ".pt";
    dmcf::save_model(path, c, *model);
    const dmcf::LoadedModel loaded = dmcf::load_model(path);
    std::remove(path.c_str());
    CHECK(loaded.config.model.name == c.model.name);
    CHECK(at::equal(loaded.model->step(s).positions, model->step(s).positions));
  }
}

TEST_CASE("Baselines: gradients reach every parameter", "[train]") {
  at::manual_seed(7);
  const dmcf::SceneState s = tiny_scene();
  const at::Tensor target = s.positions + at::randn(s.positions.sizes()) * 1e-3;
  for (const char* name : {"cconv_wbc_sph", "pointnet_wbc_sph", "gns_wbc_sph"}) {
    auto model = dmcf::build_model(shipped(name));
    const at::Tensor loss = (model->step(s).positions - target).pow(2).sum();
    loss.backward();
    for (const auto& p : model->named_parameters()) {
      INFO(name << " " << p.key());
      const at::Tensor& grad = p.value().grad();
      REQUIRE(grad.defined());
      CHECK(at::isfinite(grad).all().item<bool>());
      CHECK(grad.abs().max().item<double>() > 0);
    }
  }
}

TEST_CASE("CConv: corrections of a random model do not sum to zero (DMCF's do) on two drops", "[train]") {
  at::manual_seed(8);
  // Two drops moving towards each other, no gravity, no walls.
  dmcf::SceneState s;
  s.positions = at::cat({fluid_block(8, 8, 0.01, 0.2, 0.5), fluid_block(8, 8, 0.01, 0.27, 0.5)}, 0);
  s.velocities = at::cat({at::full({64, 2}, 0.5), at::full({64, 2}, -0.5)}, 0) * at::tensor({1.0f, 0.0f});
  s.gravity = at::zeros({2});
  s.boundary = at::zeros({0, 2});
  s.boundary_normals = at::zeros({0, 2});
  torch::NoGradGuard no_grad;

  // corrections = x' - x*, with x* = x + dt v when g = 0 (both integrators).
  const auto relative_sum = [&](dmcf::StepModel& model) {
    const at::Tensor c = (model.step(s).positions - s.positions - kDt * s.velocities).to(at::kDouble);
    return c.sum(0).norm().item<double>() / c.norm(2, 1).sum().item<double>();
  };
  dmcf::CconvOptions co;
  co.out_scale = 1;  // O(1) corrections, so that float rounding does not decide the comparison
  dmcf::Cconv cconv(co);
  const double cconv_sum = relative_sum(*cconv);
  dmcf::DmcfOptions dmo;
  dmo.out_scale = {1, 1, 0};
  dmcf::Dmcf dmcf_model(dmo);
  const double dmcf_sum = relative_sum(*dmcf_model);
  INFO("|sum c| / sum |c|: cconv " << cconv_sum << ", dmcf " << dmcf_sum);
  CHECK(cconv_sum > 0.05);
  CHECK(dmcf_sum < 1e-5);
}

TEST_CASE("Model config: keys depend on model.name, unknown keys and names are errors", "[train]") {
  using dmcf::config::parse_config;
  const auto error = [](const std::string& text) {
    try {
      parse_config(text, "test.yaml");
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const auto c = parse_config(
      "model: {name: gns, connectivity_radius: 0.03, vel_std: [1, 2], bounds: [[0, 1], [0, 2]]}\n", "test.yaml");
  CHECK(c.model.name == "gns");
  CHECK(c.model.gns.connectivity_radius == 0.03);
  CHECK(c.model.gns.vel_std == std::vector<double>{1, 2});
  CHECK(c.model.gns.bounds.size() == 2);
  CHECK(c.model.gns.bounds[1].second == 2);
  const auto p = parse_config("model: {name: pointnet, radius: 0.03, normalize: false}\n", "test.yaml");
  CHECK(p.model.pointnet.radius == 0.03);
  CHECK_FALSE(p.model.pointnet.normalize);

  CHECK_THAT(error("model:\n  name: cconv\n  kernel_sizes: [1, 4, 4]\n"),
             Catch::Contains("test.yaml:3: unknown key 'model.kernel_sizes'; the nearest valid key is 'kernel_size'"));
  CHECK_THAT(error("model:\n  name: cconv\n  raduis: 0.02\n"),
             Catch::Contains("unknown key 'model.raduis'; the nearest valid key is 'radius'"));
  // A DMCF key is not a CConv key, nor a GNS key a PointNet key.
  CHECK_THAT(error("model:\n  name: cconv\n  particle_radii: [0.01]\n"),
             Catch::Contains("unknown key 'model.particle_radii'"));
  CHECK_THAT(error("model: {name: pointnet, connectivity_radius: 0.02}\n"),
             Catch::Contains("unknown key 'model.connectivity_radius'"));
  CHECK_THAT(error("model:\n  name: gnn\n"), Catch::Contains("expected one of dmcf, cconv, pointnet, gns, found"));
  CHECK_THAT(error("model: {name: gns, dim: 2, vel_std: [1, 2, 3]}\n"),
             Catch::Contains("key 'model.vel_std': expected 2 numbers"));
  CHECK_THAT(error("model: {name: gns, bounds: [[1, 0], [0, 1]]}\n"),
             Catch::Contains("key 'model.bounds[0]': expected [min, max] with min < max"));
}
