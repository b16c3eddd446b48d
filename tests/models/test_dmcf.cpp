// The DMCF network: the reference parameter counts, the antisymmetric output (corrections sum to zero
// over fluid and boundary particles, so momentum is conserved without walls), advection and the gravity
// frame, the fluid-neighbour counts kept for the loss, and the import of the reference TF checkpoint.
#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "config/config.h"
#include "models/dmcf.h"
#include "models/layers.h"
#include "model_file/model_file.h"
#include "models/tf_checkpoint.h"
#include "support/naive_ops.h"

namespace {

int64_t parameter_count(torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

// The reference hyperparameters as the shipped configs state them.
dmcf::DmcfOptions reference(const std::string& name) {
  return dmcf::config::load_config(std::string(DMCF_SOURCE_DIR) + "/configs/" + name + ".yaml").model.dmcf;
}

dmcf::DmcfOptions liquid3d() { return reference("liquid3d"); }

// A block of fluid on a jittered lattice at spacing dx with the given lower-left corner (2D, [n, 2]).
at::Tensor fluid_block(int64_t nx, int64_t ny, double dx, double x0, double y0) {
  const at::Tensor g = at::stack(at::meshgrid({at::arange(nx), at::arange(ny)}, "ij"), -1).reshape({-1, 2}).to(at::kFloat);
  return g * dx + at::tensor({x0, y0}, at::kFloat) + (at::rand(g.sizes()) - 0.5) * (0.2 * dx);
}

}  // namespace

TEST_CASE("DMCF: parameter counts of the shipped configs equal the reference checkpoints", "[train]") {
  dmcf::Dmcf wbc(reference("wbc_sph"));
  CHECK(parameter_count(*wbc) == 537376);
  dmcf::Dmcf ramps(reference("water_ramps"));
  CHECK(parameter_count(*ramps) == 469036);
  dmcf::Dmcf liquid(liquid3d());
  CHECK(parameter_count(*liquid) == 275084);
  dmcf::Dmcf defaults(dmcf::DmcfOptions{});  // the defaults are the WBC-SPH model
  CHECK(parameter_count(*defaults) == 537376);
}

TEST_CASE("DMCF: corrections sum to zero over fluid and boundary, so no walls conserve momentum", "[train]") {
  at::manual_seed(11);
  dmcf::DmcfOptions o;
  o.out_scale = {1, 1, 0};  // unit scale so that the corrections are O(1) and the relative test is meaningful
  dmcf::Dmcf model(o);
  torch::NoGradGuard no_grad;
  const at::Tensor x = fluid_block(16, 12, 0.01, 0.3, 0.1);
  const at::Tensor v = at::randn(x.sizes()) * 0.1;
  // A floor of boundary samples under the block, normals +y.
  const at::Tensor floor_x = at::arange(20).to(at::kFloat) * 0.01 + 0.29;
  const at::Tensor b = at::stack({floor_x, at::full({20}, 0.09)}, 1);
  const at::Tensor n = at::stack({at::zeros({20}), at::ones({20})}, 1);
  const at::Tensor gravity = at::tensor({0.3f, -9.81f});

  const dmcf::StepResult step = model->forward(x, v, gravity, b, n);
  REQUIRE(step.positions.sizes() == x.sizes());
  REQUIRE(step.corrections.size(0) > x.size(0));  // boundary rows are part of the output
  const double total = step.corrections.sum(0).abs().max().item<double>();
  const double scale = step.corrections.abs().sum().item<double>();
  INFO("|sum corrections| " << total << ", sum |corrections| " << scale);
  CHECK(scale > 0);
  CHECK(total <= 1e-6 * scale);
  CHECK(step.corrections.select(1, 2).abs().max().item<double>() == 0);  // 2D stays in the plane

  // Two drops, no walls, no gravity: the fluid's total momentum does not change.
  const at::Tensor drops = at::cat({fluid_block(8, 8, 0.01, 0.2, 0.5), fluid_block(8, 8, 0.01, 0.27, 0.5)}, 0);
  const at::Tensor dv =
      at::cat({at::tensor({1.0f, 0.0f}).expand({64, 2}), at::tensor({-0.5f, 0.0f}).expand({64, 2})}, 0);
  const at::Tensor none = at::empty({0, 2});
  o.gravity_transform = false;
  dmcf::Dmcf free_model(o);
  const dmcf::StepResult s2 = free_model->forward(drops, dv, at::zeros({2}), none, none);
  const double before = dv.sum(0).abs().max().item<double>() + 1e-30;
  const double drift = (s2.velocities.sum(0) - dv.sum(0)).abs().max().item<double>();
  const double moved = (s2.velocities - dv).abs().sum().item<double>();
  INFO("momentum drift " << drift << " (velocity change " << moved << ", initial |sum v| " << before << ")");
  CHECK(moved > 0);
  CHECK(drift <= 1e-6 * moved);
}

TEST_CASE("DMCF: with zero output scale a step is advection, in any gravity frame", "[train]") {
  at::manual_seed(12);
  for (const bool transform : {false, true}) {
    dmcf::DmcfOptions o;
    o.out_scale = {0, 0, 0};
    o.gravity_transform = transform;
    dmcf::Dmcf model(o);
    torch::NoGradGuard no_grad;
    const at::Tensor x = fluid_block(6, 5, 0.01, 0.4, 0.4), v = at::randn({30, 2});
    const at::Tensor g = at::tensor({4.0f, -7.0f});
    const dmcf::StepResult s = model->forward(x, v, g, at::empty({0, 2}), at::empty({0, 2}));
    const at::Tensor v_star = v + o.dt * g;
    INFO("gravity transform " << transform);
    CHECK((s.positions - (x + o.dt * v_star)).abs().max().item<float>() < 1e-6f);
    CHECK((s.velocities - v_star).abs().max().item<float>() < 1e-3f);
  }
}

TEST_CASE("DMCF: the gravity rotation maps gravity onto -y", "[train]") {
  const auto down = at::tensor({0.0, -1.0, 0.0}, at::kDouble);
  for (const auto& g : {at::tensor({3.0, -4.0, 0.0}, at::kDouble), at::tensor({1.0, 2.0, -2.0}, at::kDouble),
                        at::tensor({0.0, -9.81, 0.0}, at::kDouble)}) {
    const at::Tensor R = dmcf::gravity_rotation(g);
    CHECK((at::mv(R, g / g.norm()) - down).abs().max().item<double>() < 1e-12);
    CHECK((at::mm(R, R.t()) - at::eye(3, at::kDouble)).abs().max().item<double>() < 1e-12);
  }
  CHECK(at::equal(dmcf::gravity_rotation(at::tensor({0.0, 2.0, 0.0}, at::kDouble)), -at::eye(3, at::kDouble)));
  CHECK(at::equal(dmcf::gravity_rotation(at::zeros({3}, at::kDouble)), at::eye(3, at::kDouble)));
}

TEST_CASE("DMCF: fluid neighbour counts for the loss include the particle itself, not the walls", "[train]") {
  at::manual_seed(13);
  dmcf::Dmcf model(dmcf::DmcfOptions{});
  torch::NoGradGuard no_grad;
  const at::Tensor x = fluid_block(7, 7, 0.008, 0.5, 0.5), v = at::zeros({49, 2});
  // Counted after advection, where the step's convolutions see the particles.
  const at::Tensor xs = at::cat({x, at::zeros({49, 1})}, 1) + 0.0025 * (0.0025 * at::tensor({0.0f, -9.81f, 0.0f}));
  const auto nb = dmcf::naive::naive_radius_search(xs, xs, 0.01, false);
  const at::Tensor want = nb.row_splits.slice(0, 1) - nb.row_splits.slice(0, 0, -1);
  const dmcf::StepResult s = model->forward(x, v, at::tensor({0.0f, -9.81f}), at::empty({0, 2}), at::empty({0, 2}));
  CHECK(at::equal(s.fluid_neighbors, want));
  // A floor of boundary samples within the radius of the lowest row: those rows' lists hold walls too.
  const at::Tensor floor_x = at::arange(8).to(at::kFloat) * 0.008 + 0.5;
  const at::Tensor b = at::stack({floor_x, at::full({8}, 0.495)}, 1);
  const at::Tensor n = at::stack({at::zeros({8}), at::ones({8})}, 1);
  CHECK(at::equal(model->forward(x, v, at::tensor({0.0f, -9.81f}), b, n).fluid_neighbors, want));
}

// The published Liquid3d checkpoint (tests/data/external/dmcf/Liquid3d, PROVENANCE.md there).
namespace {

const std::string kLiquid3d = std::string(DMCF_EXTERNAL_DIR) + "/dmcf/Liquid3d/ckpt";

}  // namespace

TEST_CASE("add_linear_product: the row ranges on threads give addmm's product, and with gradients addmm_'s", "[train]") {
  at::manual_seed(21);
  const int threads = at::get_num_threads();
  at::set_num_threads(2);  // the row ranges need two threads even on a one-core machine
  const at::Tensor x = at::randn({20000, 32}), w = at::randn({16, 32}), base = at::randn({20000, 16});
  const at::Tensor want = base.addmm(x, w.t());
  const at::Tensor wg = w.clone().requires_grad_(true);
  {
    // A Linear's weight requires grad: under no_grad the product records no graph, on any thread.
    torch::NoGradGuard no_grad;
    at::Tensor out = base.clone();
    dmcf::add_linear_product(out, x, wg);
    CHECK(at::allclose(out, want, 1e-5, 1e-5));
    CHECK(!out.requires_grad());
    CHECK(!out.grad_fn());
  }
  at::Tensor out = base.clone();
  dmcf::add_linear_product(out, x, wg);
  out.sum().backward();
  CHECK(at::allclose(out.detach(), want, 1e-5, 1e-5));
  CHECK(at::allclose(wg.grad(), at::ones({20000, 16}).t().mm(x), 1e-4, 1e-4));
  at::set_num_threads(threads);
}

TEST_CASE("finish_layer: one pass equals ATen's bias, residual and relu, also with gradients", "[train]") {
  at::manual_seed(22);
  for (const auto dtype : {at::kFloat, at::kDouble})
    for (const bool with_bias : {false, true})
      for (const bool with_residual : {false, true}) {
        const auto opts = at::TensorOptions().dtype(dtype);
        at::Tensor base = at::randn({5000, 24}, opts);
        base.index_put_({0, 3}, NAN);   // relu keeps NaN
        base.index_put_({1, 5}, -0.0);  // and -0 (at::equal does not tell -0 from 0: checked below)
        const at::Tensor bias = with_bias ? at::randn({24}, opts) : at::Tensor();
        const at::Tensor residual = with_residual ? at::randn({5000, 24}, opts) : at::Tensor();
        at::Tensor want_out = base.clone();
        if (with_bias) want_out.add_(bias);
        if (with_residual) want_out.add_(residual);
        const at::Tensor want = at::relu(want_out);
        at::Tensor out = base.clone();
        const at::Tensor got = dmcf::finish_layer(out, bias, residual);
        INFO("dtype " << dtype << " bias " << with_bias << " residual " << with_residual);
        CHECK(at::equal(out.nan_to_num(7), want_out.nan_to_num(7)));
        CHECK(at::equal(got.nan_to_num(7), want.nan_to_num(7)));
        CHECK(std::isnan(got[0][3].item<double>()));
        if (!with_bias && !with_residual) {
          CHECK(std::signbit(want[1][5].item<double>()));
          CHECK(std::signbit(got[1][5].item<double>()));
        }
      }
  // A bias that requires grad: the sums and relu are recorded, as ATen's.
  const at::Tensor bias = at::randn({8}).requires_grad_(true);
  at::Tensor out = at::randn({100, 8});
  const at::Tensor got = dmcf::finish_layer(out, bias, at::Tensor());
  REQUIRE(got.grad_fn());
  got.sum().backward();
  CHECK(bias.grad().defined());
}

TEST_CASE("TF checkpoint: the Liquid3d reference imports completely", "[train]") {
  const auto vars = dmcf::read_tf_checkpoint(kLiquid3d);
  REQUIRE(vars.count("model/sym_convs/0/kernel") == 1);
  CHECK(vars.at("model/sym_convs/0/kernel").shape == std::vector<int64_t>{6, 3, 6, 32, 3});
  CHECK(vars.at("model/fluid_convs/kernel").shape == std::vector<int64_t>{4, 4, 4, 4, 8});
  for (const auto& [name, v] : vars) CHECK(name.find("OPTIMIZER_SLOT") == std::string::npos);

  dmcf::Dmcf model(liquid3d());
  CHECK(dmcf::import_tf_checkpoint(*model, vars) == 275084);
  // Values land where they belong: the ASCC half kernel as is, Dense kernels transposed.
  const auto& sym = vars.at("model/sym_convs/0/kernel");
  const auto& dense = vars.at("model/denses/1/1/0/1/kernel");  // layer 2, scale 1: [8, 16]
  auto params = model->named_parameters();
  CHECK(params["sym_convs.half_kernel"].flatten()[100].item<float>() == sym.values[100]);
  CHECK(params["dense2_1.weight"].sizes() == at::IntArrayRef({16, 8}));
  CHECK(params["dense2_1.weight"][3][5].item<float>() == dense.values[5 * 16 + 3]);
  CHECK(params["conv1_0to2.kernel"].sizes() == at::IntArrayRef({4, 4, 4, 24, 4}));  // _all_convs/4: scale 0 -> 2
  CHECK(at::equal(params["conv1_0to2.kernel"].flatten(),
                  torch::from_blob(const_cast<float*>(vars.at("model/_all_convs/4/1/kernel").values.data()),
                                   {4 * 4 * 4 * 24 * 4})));
}

TEST_CASE("TF checkpoint: missing variables, wrong shapes and corrupt bytes are refused", "[train]") {
  auto vars = dmcf::read_tf_checkpoint(kLiquid3d);
  dmcf::Dmcf model(liquid3d());
  auto missing = vars;
  missing.erase("model/_all_convs/7/1/kernel");
  CHECK_THROWS_WITH(dmcf::import_tf_checkpoint(*model, missing), Catch::Contains("missing model/_all_convs/7/1/kernel"));
  // The WBC-SPH architecture has other shapes: every mismatch is listed.
  dmcf::Dmcf wbc(dmcf::DmcfOptions{});
  CHECK_THROWS_WITH(dmcf::import_tf_checkpoint(*wbc, vars), Catch::Contains("model/fluid_convs/kernel has shape"));

  // A flipped byte in the tensor data fails its CRC.
  const std::string dir = std::string(std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "/tmp") + "/dmcf-ckpt-test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::filesystem::copy_file(kLiquid3d + ".index", dir + "/ckpt.index");
  std::filesystem::copy_file(kLiquid3d + ".data-00000-of-00001", dir + "/ckpt.data-00000-of-00001");
  std::filesystem::permissions(dir + "/ckpt.data-00000-of-00001", std::filesystem::perms::owner_write,
                               std::filesystem::perm_options::add);
  {
    std::fstream f(dir + "/ckpt.data-00000-of-00001", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(1000);
    f.put('\x5a');
  }
  CHECK_THROWS_WITH(dmcf::read_tf_checkpoint(dir + "/ckpt"), Catch::Contains("CRC-32C mismatch"));
  CHECK_THROWS_WITH(dmcf::read_tf_checkpoint(dir + "/nothing"), Catch::Contains("cannot open"));
  std::filesystem::remove_all(dir);
}

namespace {

// Writes `text` to a config file in the temporary directory and returns its path.
std::string config_file(const std::string& name, const std::string& text) {
  const std::string path = std::string(std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "/tmp") + "/" + name;
  std::ofstream(path) << text;
  return path;
}

}  // namespace

TEST_CASE("model configs: unknown keys and bad values name the file, line and key", "[train]") {
  using Catch::Contains;
  const std::string typo = config_file("dmcf-typo.yaml", "model:\n  name: dmcf\n  layer_chanels: [[8], [16], [32]]\n");
  CHECK_THROWS_WITH(dmcf::config::load_config(typo),
                    Contains(typo + ":3: unknown key 'model.layer_chanels'; the nearest valid key is 'layer_channels'"));
  const std::string bad = config_file("dmcf-bad.yaml", "model:\n  strides: [1, two]\n");
  CHECK_THROWS_WITH(dmcf::config::load_config(bad), Contains("key 'model.strides[1]': expected an integer >= 1"));
  const std::string other = config_file("dmcf-other.yaml", "model:\n  name: gnn\n");
  CHECK_THROWS_WITH(dmcf::config::load_config(other), Contains("key 'model.name': expected one of dmcf, cconv, pointnet, gns"));
  const std::string top = config_file("dmcf-top.yaml", "modle: {}\n");
  CHECK_THROWS_WITH(dmcf::config::load_config(top), Contains("unknown key 'modle'; the nearest valid key is 'model'"));
  CHECK_THROWS_WITH(dmcf::config::load_config("/nonexistent/c.yaml"), Contains("cannot open the config file"));
}

TEST_CASE("dmcf summary prints the layer table and the parameter count", "[train]") {
  const std::string cmd = std::string(DMCF_BINARY) + " summary --config " + DMCF_SOURCE_DIR + "/configs/wbc_sph.yaml";
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p);
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  CHECK(pclose(p) == 0);
  CHECK(out.find("sym_convs        ascc      32 -> 2") != std::string::npos);
  CHECK(out.find("\nparameters: 537376\n") != std::string::npos);
  CHECK(std::system((std::string(DMCF_BINARY) + " summary 2>/dev/null").c_str()) == 2 * 256);  // usage error
}

namespace {

std::string temp_path(const std::string& name) {
  return std::string(std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "/tmp") + "/" + name;
}

// Runs a dmcf command line; returns (exit code, stdout).
std::pair<int, std::string> run_dmcf(const std::string& args) {
  FILE* p = popen((std::string(DMCF_BINARY) + " " + args + " 2>/dev/null").c_str(), "r");
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace

TEST_CASE("model files: save and load keep the config and every parameter", "[train]") {
  at::manual_seed(21);
  const auto c = dmcf::config::load_config(std::string(DMCF_SOURCE_DIR) + "/configs/water_ramps.yaml");
  const dmcf::ModelPtr model = dmcf::build_model(c);
  const std::string path = temp_path("dmcf-model-test.pt");
  dmcf::save_model(path, c, *model);
  const dmcf::LoadedModel loaded = dmcf::load_model(path);
  CHECK(loaded.config.text == c.text);
  auto a = model->named_parameters(), b = loaded.model->named_parameters();
  REQUIRE(a.size() == b.size());
  for (const auto& p : a) CHECK(at::equal(p.value(), b[p.key()]));
  CHECK_THROWS_WITH(dmcf::load_model(std::string(DMCF_SOURCE_DIR) + "/configs/wbc_sph.yaml"),
                    Catch::Contains("not a dmcf model file"));
  std::filesystem::remove(path);
}

TEST_CASE("dmcf init and dmcf import-tf write model files", "[train]") {
  const std::string cfg = std::string(DMCF_SOURCE_DIR) + "/configs/";
  const std::string a = temp_path("dmcf-init-a.pt"), b = temp_path("dmcf-init-b.pt"), c = temp_path("dmcf-init-c.pt");
  REQUIRE(run_dmcf("init --config " + cfg + "wbc_sph.yaml --out " + a + " --seed 3").first == 0);
  REQUIRE(run_dmcf("init --config " + cfg + "wbc_sph.yaml --out " + b + " --seed 3").first == 0);
  REQUIRE(run_dmcf("init --config " + cfg + "wbc_sph.yaml --out " + c + " --seed 4").first == 0);
  const auto ka = dmcf::load_model(a).model->named_parameters()["conv2_1to0.kernel"];
  CHECK(at::equal(ka, dmcf::load_model(b).model->named_parameters()["conv2_1to0.kernel"]));
  CHECK(!at::equal(ka, dmcf::load_model(c).model->named_parameters()["conv2_1to0.kernel"]));

  const std::string ckpt = std::string(DMCF_EXTERNAL_DIR) + "/dmcf/Liquid3d";
  const std::string out = temp_path("dmcf-liquid3d.pt");
  const auto [code, text] = run_dmcf("import-tf --checkpoint " + ckpt + " --config " + cfg + "liquid3d.yaml --out " + out);
  CHECK(code == 0);
  CHECK(text.find("assigned 275084 parameters") != std::string::npos);
  const auto vars = dmcf::read_tf_checkpoint(ckpt + "/ckpt");
  const auto& sym = vars.at("model/sym_convs/0/kernel").values;
  CHECK(dmcf::load_model(out).model->named_parameters()["sym_convs.half_kernel"].flatten()[7].item<float>() == sym[7]);

  // A checkpoint of another architecture: exit 1 and no output.
  const std::string wrong = temp_path("dmcf-wrong.pt");
  std::filesystem::remove(wrong);
  CHECK(run_dmcf("import-tf --checkpoint " + ckpt + " --config " + cfg + "wbc_sph.yaml --out " + wrong).first == 1);
  CHECK(!std::filesystem::exists(wrong));
  CHECK(run_dmcf("init --config " + cfg + "wbc_sph.yaml").first == 2);  // usage: --out missing
  for (const auto& f : {a, b, c, out}) std::filesystem::remove(f);
}
