// The ablation switches of the DMCF model (the paper's Table 2) and their configs in configs/ablations:
// every config builds, steps and exports; the plain CConv output breaks momentum conservation that ASCC
// keeps; particle query points are a subset of the particles; boundary features reach the trunk layers.
#include <torch/script.h>
#include <torch/torch.h>
// The jit headers bring glog, whose CHECK would shadow Catch's.
#undef CHECK
#include <catch2/catch.hpp>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>

#include "config/config.h"
#include "export/export.h"
#include "models/dmcf.h"
#include "model_file/model_file.h"

namespace fs = std::filesystem;

namespace {

const std::string kAblations = std::string(DMCF_SOURCE_DIR) + "/configs/ablations";

int64_t parameter_count(torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

// A block of fluid on a jittered lattice at spacing dx with the given lower-left corner (2D, [n, 2]).
at::Tensor fluid_block(int64_t nx, int64_t ny, double dx, double x0, double y0) {
  const at::Tensor g = at::stack(at::meshgrid({at::arange(nx), at::arange(ny)}, "ij"), -1).reshape({-1, 2}).to(at::kFloat);
  return g * dx + at::tensor({x0, y0}, at::kFloat) + (at::rand(g.sizes()) - 0.5) * (0.2 * dx);
}

// A floor of boundary samples under the block at y = 0.09, normals +y.
std::pair<at::Tensor, at::Tensor> floor_samples() {
  const at::Tensor x = at::arange(24).to(at::kFloat) * 0.005 + 0.29;
  return {at::stack({x, at::full({24}, 0.09)}, 1), at::stack({at::zeros({24}), at::ones({24})}, 1)};
}

// Copies every parameter of `from` into the same-named one of `to` (absent names are skipped).
void copy_parameters(torch::nn::Module& from, torch::nn::Module& to) {
  torch::NoGradGuard no_grad;
  auto dst = to.named_parameters();
  for (const auto& p : from.named_parameters())
    if (at::Tensor* q = dst.find(p.key())) q->copy_(p.value());
}

// Sets every parameter of module `name` (and its children) to zero.
void zero_module(torch::nn::Module& model, const std::string& name) {
  torch::NoGradGuard no_grad;
  int zeroed = 0;
  for (const auto& p : model.named_parameters())
    if (p.key().rfind(name + ".", 0) == 0) p.value().zero_(), ++zeroed;
  REQUIRE(zeroed > 0);
}

}  // namespace

TEST_CASE("ablation configs: each loads, builds, steps finitely and exports the same step", "[train]") {
  // Hand-computed counts (kernel [1, 8, 8]: 64 cells; a conv Cin -> Cout has 64 Cin Cout + Cout parameters):
  // cconv output: ASCC's half kernel 4*8*32*2 = 2048 becomes 64*32*2 + 2 = 4098 (+2050);
  // boundary in all layers: a 4 -> c conv per trunk output, 257 c for c in 16,8,4,4 / 32,16,8,4 (twice) / 32
  // (sum 184): +47288; single scale: 5752 (preprocessing) + 24992 + 33344 + 66624 + 66624 + 2048.
  const std::map<std::string, int64_t> expected = {
      {"wbc_sph_cconv_output", 537376 + 2050},     {"wbc_sph_single_scale", 199384},
      {"wbc_sph_no_voxel_queries", 537376},        {"wbc_sph_no_prerollout", 537376},
      {"wbc_sph_no_gravity_transform", 537376},    {"wbc_sph_boundary_all_layers", 537376 + 47288},
      {"wbc_sph_fraction_0.25", 537376},
  };
  std::set<std::string> seen;
  const fs::path tmp = fs::temp_directory_path() / ("dmcf-ablations-" + std::to_string(::getpid()));
  fs::create_directories(tmp);
  for (const auto& entry : fs::directory_iterator(kAblations)) {
    if (entry.path().extension() != ".yaml") continue;
    const std::string name = entry.path().stem().string();
    INFO("config " << entry.path().string());
    seen.insert(name);
    torch::manual_seed(7);
    // Raised output scale: the network's correction, not advection, dominates the compared step.
    const auto config = dmcf::config::load_config(entry.path().string(), {"model.out_scale=[0.01, 0.01, 0]"});
    const dmcf::ModelPtr model = dmcf::build_model(config);
    const int64_t count = parameter_count(*model);
    WARN(name << ": " << count << " parameters");
    REQUIRE(expected.count(name) == 1);
    CHECK(count == expected.at(name));

    const at::Tensor x = fluid_block(14, 10, 0.005, 0.3, 0.1), v = at::randn(x.sizes()) * 0.3;
    const auto [b, n] = floor_samples();
    const at::Tensor g = at::tensor({2.0f, -9.0f});
    torch::NoGradGuard no_grad;
    const dmcf::StepResult s = model->step({x, v, {}, g, b, n});
    REQUIRE(s.positions.sizes() == x.sizes());
    CHECK(at::isfinite(s.positions).all().item<bool>());
    CHECK(at::isfinite(s.velocities).all().item<bool>());
    CHECK((s.corrections.slice(0, 0, x.size(0)).abs().max().item<double>() > 0));

    const std::string file = (tmp / (name + ".pt")).string();
    dmcf::export_torchscript({config, model}, file);
    torch::jit::Module m = torch::jit::load(file);
    const auto out = m.forward({x, v, b, n, g}).toTuple();
    const at::Tensor xs = out->elements()[0].toTensor(), vs = out->elements()[1].toTensor();
    const double dd = ((xs - s.positions).abs().max() / (s.positions - x).abs().max()).item<double>();
    INFO("exported vs native: max |position difference| / max |displacement| = " << dd);
    // float32 rounding through the network: the exported step's windows take ATen's sqrt, which LibTorch 2.x
    // rounds 1 ulp off at times (up to 2.3e-5 measured with 2.11; below 1e-5 with 1.13, whose sqrt is exact).
    CHECK(dd <= 1e-4);
    CHECK(((vs - s.velocities).abs().max() / s.velocities.abs().max()).item<double>() <= 1e-4);
  }
  fs::remove_all(tmp);
  CHECK(seen.size() == expected.size());
}

TEST_CASE("ablation switches: the defaults are the reference, bad values are refused", "[train]") {
  const dmcf::DmcfOptions o;
  CHECK(o.output == dmcf::DmcfOptions::Output::Ascc);
  CHECK(o.query_points == dmcf::DmcfOptions::QueryPoints::Voxel);
  CHECK_FALSE(o.boundary_all_layers);
  const auto c = dmcf::config::parse_config("model:\n  name: dmcf\n", "defaults.yaml");
  CHECK(c.model.dmcf.output == dmcf::DmcfOptions::Output::Ascc);
  CHECK_THROWS_WITH(dmcf::config::parse_config("model:\n  output: ascc2\n", "bad.yaml"),
                    Catch::Contains("key 'model.output': expected ascc or cconv"));
  CHECK_THROWS_WITH(dmcf::config::parse_config("model:\n  query_points: grid\n", "bad.yaml"),
                    Catch::Contains("key 'model.query_points': expected voxel or particles"));
  CHECK_THROWS_WITH(dmcf::config::parse_config("model:\n  boundary_all_layers: sometimes\n", "bad.yaml"),
                    Catch::Contains("model.boundary_all_layers"));
  const auto set = dmcf::config::parse_config("model:\n  name: dmcf\n", "set.yaml",
                                              {"model.output=cconv", "model.query_points=particles"});
  CHECK(set.model.dmcf.output == dmcf::DmcfOptions::Output::Cconv);
  CHECK(set.model.dmcf.query_points == dmcf::DmcfOptions::QueryPoints::Particles);
}

TEST_CASE("output: cconv does not conserve momentum, ascc does", "[train]") {
  at::manual_seed(31);
  dmcf::DmcfOptions o;
  o.out_scale = {1, 1, 0};  // O(1) corrections, so that float rounding does not decide the comparison
  o.gravity_transform = false;
  // Two drops, no walls, no gravity: momentum changes only through the corrections.
  const at::Tensor x = at::cat({fluid_block(8, 8, 0.005, 0.2, 0.5), fluid_block(8, 8, 0.005, 0.235, 0.5)}, 0);
  const at::Tensor v =
      at::cat({at::tensor({1.0f, 0.0f}).expand({64, 2}), at::tensor({-0.5f, 0.0f}).expand({64, 2})}, 0);
  const at::Tensor none = at::empty({0, 2});
  torch::NoGradGuard no_grad;
  for (const auto output : {dmcf::DmcfOptions::Output::Ascc, dmcf::DmcfOptions::Output::Cconv}) {
    o.output = output;
    dmcf::Dmcf model(o);
    const dmcf::StepResult s = model->forward(x, v, at::zeros({2}), none, none);
    const double drift = (s.velocities.sum(0) - v.sum(0)).abs().max().item<double>();
    const double moved = (s.velocities - v).abs().sum().item<double>();
    const double total = s.corrections.sum(0).abs().max().item<double>();
    const double scale = s.corrections.abs().sum().item<double>();
    const bool ascc = output == dmcf::DmcfOptions::Output::Ascc;
    INFO((ascc ? "ascc" : "cconv") << ": momentum drift " << drift << " of velocity change " << moved
                                   << "; |sum corrections| " << total << " of sum |corrections| " << scale);
    REQUIRE(moved > 0);
    CHECK(s.corrections.size(0) == x.size(0));  // no walls: fluid rows only either way
    if (ascc) {
      CHECK(drift <= 1e-6 * moved);
      CHECK(total <= 1e-6 * scale);
    } else {
      CHECK(drift >= 1e-2 * moved);
      CHECK(total >= 1e-2 * scale);
    }
  }
}

TEST_CASE("query_points: particles picks the lowest-index point of each occupied voxel cell", "[train]") {
  at::manual_seed(32);
  const at::Tensor pts = at::cat({at::rand({300, 2}) * 0.2, at::zeros({300, 1})}, 1);
  const std::vector<double> voxel = {0.005, 0.005, 0};
  for (const int64_t stride : {2, 4, 8}) {
    const at::Tensor q = dmcf::particle_query_points(pts, voxel, stride);
    // Independent reference: the same cells by a loop over the points (float arithmetic, as the model's).
    const at::Tensor c = pts.mean(0);
    const float cell = static_cast<float>(0.005 * static_cast<double>(stride));
    std::map<std::pair<int64_t, int64_t>, int64_t> first;  // cell -> lowest index
    const auto a = pts.accessor<float, 2>();
    const float cx = c[0].item<float>(), cy = c[1].item<float>();
    for (int64_t i = 0; i < pts.size(0); ++i)
      first.emplace(std::make_pair(static_cast<int64_t>(std::floor((a[i][0] - cx) / cell)),
                                   static_cast<int64_t>(std::floor((a[i][1] - cy) / cell))),
                    i);
    std::vector<int64_t> idx;
    for (const auto& kv : first) idx.push_back(kv.second);
    std::sort(idx.begin(), idx.end());
    INFO("stride " << stride << ": " << q.size(0) << " points, " << idx.size() << " occupied cells");
    REQUIRE(q.size(0) == static_cast<int64_t>(idx.size()));
    CHECK(at::equal(q, pts.index_select(0, at::tensor(idx, at::kLong))));
    CHECK(q.size(0) < pts.size(0));
  }
  CHECK(dmcf::particle_query_points(at::empty({0, 3}), voxel, 2).size(0) == 0);
}

TEST_CASE("query_points: particles changes the coarse scales only", "[train]") {
  at::manual_seed(33);
  dmcf::DmcfOptions o;
  o.out_scale = {1, 1, 0};
  dmcf::Dmcf voxel(o);
  o.query_points = dmcf::DmcfOptions::QueryPoints::Particles;
  dmcf::Dmcf particles(o);
  copy_parameters(*voxel, *particles);
  const at::Tensor x = fluid_block(12, 10, 0.005, 0.3, 0.1), v = at::randn(x.sizes()) * 0.3;
  const auto [b, n] = floor_samples();
  torch::NoGradGuard no_grad;
  const at::Tensor g = at::tensor({0.0f, -9.81f});
  const dmcf::StepResult a = voxel->forward(x, v, g, b, n), c = particles->forward(x, v, g, b, n);
  CHECK_FALSE(at::allclose(a.corrections, c.corrections));
  // A single scale has no coarse points: the switch changes nothing.
  o.strides = {1};
  o.particle_radii = {0.01};
  o.layer_channels = {{8}, {16}, {32}, {32}};
  dmcf::Dmcf one(o);
  o.query_points = dmcf::DmcfOptions::QueryPoints::Voxel;
  dmcf::Dmcf one_voxel(o);
  copy_parameters(*one, *one_voxel);
  CHECK(at::equal(one->forward(x, v, g, b, n).corrections, one_voxel->forward(x, v, g, b, n).corrections));
}

TEST_CASE("boundary_all_layers: boundary normals reach the trunk beyond the first layer", "[train]") {
  at::manual_seed(34);
  dmcf::DmcfOptions o;
  o.out_scale = {1, 1, 0};
  const at::Tensor x = fluid_block(12, 10, 0.005, 0.3, 0.1), v = at::randn(x.sizes()) * 0.3;
  const auto [b, n] = floor_samples();
  const at::Tensor tilted = at::stack({at::full({b.size(0)}, 0.6), at::full({b.size(0)}, 0.8)}, 1);
  const at::Tensor g = at::tensor({0.0f, -9.81f});
  torch::NoGradGuard no_grad;
  // The normals reach the default model through the preprocessing obstacle branch only.
  dmcf::Dmcf plain(o);
  for (const char* m : {"obs_convs", "obs_dense"}) zero_module(*plain, m);
  CHECK(at::equal(plain->forward(x, v, g, b, n).corrections, plain->forward(x, v, g, b, tilted).corrections));

  o.boundary_all_layers = true;
  dmcf::Dmcf all(o);
  for (const char* m : {"obs_convs", "obs_dense", "bnd_conv1_to0", "bnd_conv1_to1", "bnd_conv1_to2", "bnd_conv1_to3"})
    zero_module(*all, m);
  const at::Tensor before = all->forward(x, v, g, b, n).corrections;
  const double change = (all->forward(x, v, g, b, tilted).corrections - before).abs().max().item<double>();
  INFO("change of the corrections with tilted normals: " << change << " (max |correction| "
                                                          << before.abs().max().item<double>() << ")");
  CHECK(change > 1e-3 * before.abs().max().item<double>());
  // With the later layers' boundary convolutions zeroed too, the dependence is gone: it came through them.
  for (const char* m : {"bnd_conv2_to0", "bnd_conv2_to1", "bnd_conv2_to2", "bnd_conv2_to3", "bnd_conv3_to0",
                        "bnd_conv3_to1", "bnd_conv3_to2", "bnd_conv3_to3", "bnd_conv4_to0"})
    zero_module(*all, m);
  CHECK(at::equal(all->forward(x, v, g, b, n).corrections, all->forward(x, v, g, b, tilted).corrections));
}
