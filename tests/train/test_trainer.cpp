// The trainer (dmcf.md 3): schedules against hand tables, the loss, the pre-rollout's early stop, a training
// step's gradient against float64 central differences, and `dmcf train` runs: the loss decreases, resume equals
// an uninterrupted run, SIGINT writes a checkpoint, a non-finite loss stops, config errors name the key.
#include <ATen/ATen.h>
#include <catch2/catch.hpp>
#include <sys/wait.h>
#include <torch/torch.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "config/config.h"
#include "models/dmcf.h"
#include "models/model_file.h"
#include "train/trainer.h"
#include "train_test_util.h"

namespace fs = std::filesystem;
using namespace dmcf::train::test;

namespace {

std::vector<std::vector<double>> csv_rows(const fs::path& p) {
  std::istringstream in(read(p));
  std::string line;
  std::getline(in, line);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) row.push_back(cell.empty() ? NAN : std::stod(cell));
    row.resize(8, NAN);  // a trailing empty cell (no validation) is not read by getline
    rows.push_back(row);
  }
  return rows;
}

}  // namespace

TEST_CASE("train schedules: learning rate, window, fade-in weights and Wmax against hand tables", "[train]") {
  const dmcf::config::TrainConfig c;  // the WBC-SPH reference
  CHECK(c.learning_rate(0) == 1e-3);
  CHECK(c.learning_rate(19999) == 1e-3);
  CHECK(c.learning_rate(20000) == 5e-4);
  CHECK(c.learning_rate(44999) == Approx(1e-3 / 32));
  CHECK(c.learning_rate(45000) == Approx(1e-3 / 64));
  CHECK(c.learning_rate(49999) == Approx(1e-3 / 64));
  CHECK(c.wmax.at(9999) == 0);
  CHECK(c.wmax.at(10000) == 5);
  CHECK(c.wmax.at(20000) == 10);
  CHECK(c.wmax.at(30000) == 20);
  CHECK(c.step_weights(0) == std::vector<double>{1, 1, 1});
  CHECK(c.step_weights(14999) == std::vector<double>{1, 1, 1});
  // From 15000 the window has 5 steps; the 2 new ones fade in: a = (it - 15000 + 1) / 200, w_k = clip(a - k/2).
  const std::vector<std::pair<int64_t, std::vector<double>>> table = {
      {15000, {1, 1, 1, 0.005, 0}},
      {15099, {1, 1, 1, 0.5, 0}},
      {15149, {1, 1, 1, 0.75, 0.25}},
      {15199, {1, 1, 1, 1, 0.5}},
      {15299, {1, 1, 1, 1, 1}},
      {40000, {1, 1, 1, 1, 1}}};
  for (const auto& [it, w] : table) {
    INFO(it);
    const auto got = c.step_weights(it);
    REQUIRE(got.size() == w.size());
    for (std::size_t k = 0; k < w.size(); ++k) CHECK(got[k] == Approx(w[k]).margin(1e-12));
  }
}

TEST_CASE("train loss: the neighbour-weighted distance of dmcf.md 3", "[train]") {
  dmcf::config::TrainConfig c;
  const at::Tensor pred = at::tensor({0.0, 0.0, 1.0, 0.0}, at::kDouble).view({2, 2});
  const at::Tensor gt = at::tensor({3.0, 4.0, 1.0, 0.0}, at::kDouble).view({2, 2});
  const at::Tensor n = at::tensor({2, 16}, at::kLong);
  // 1000 * mean(exp(-0.0625 * 2) * (25 + 1e-9)^0.5, exp(-1) * (1e-9)^0.5)
  const double expected = 1000 * 0.5 * (std::exp(-0.125) * std::sqrt(25 + 1e-9) + std::exp(-1.0) * std::sqrt(1e-9));
  CHECK(dmcf::train::position_loss(pred, gt, n, c).item<double>() == Approx(expected).epsilon(1e-12));
}

TEST_CASE("pre-rollout: stops after the step whose density error exceeds the threshold and grew", "[train]") {
  const auto run = [](std::vector<double> errors, int64_t w) {
    std::size_t k = 0;
    const int64_t taken = dmcf::train::pre_rollout(w, 0.2, [&] { return errors.at(k++); });
    CHECK(std::size_t(taken) == k);  // the state is that after the last step taken
    return taken;
  };
  CHECK(run({0.05, 0.1, 0.15, 0.19}, 4) == 4);
  CHECK(run({0.05, 0.25, 0.3, 0.4}, 4) == 2);
  CHECK(run({0.3, 0.1}, 2) == 1);
  CHECK(run({}, 0) == 0);
  // A real density: a lattice squeezed by 10% has a higher maximum density than the lattice.
  const at::Tensor grid =
      at::stack(at::meshgrid({at::arange(6), at::arange(6)}, "ij"), -1).reshape({-1, 2}).to(at::kFloat) * 0.05f;
  const double rho = dmcf::train::max_density(grid, at::zeros({0, 2}), 0.1);
  CHECK(rho == Approx(1 + 4 * std::pow(1 - 0.25, 3) + 4 * std::pow(1 - 0.5, 3)).epsilon(1e-5));  // 9 neighbours
  CHECK(dmcf::train::max_density(grid * 0.9f, at::zeros({0, 2}), 0.1) > rho);
}

// One step (window 1): the convolutions take no gradient with respect to particle positions (as Open3D's and
// the reference's), so over a longer window the gradient flows through the features and the position update
// only, and central differences would also see the geometry.
TEST_CASE("input noise: DMCF jitter on the first frame, GNS random walk on the velocities", "[train]") {
  using Noise = dmcf::config::TrainConfig::Noise;
  const int64_t n = 20000;
  const double std = 3e-4, dt = 0.0025;
  std::mt19937_64 rng(7);
  const auto jitter = dmcf::train::draw_noise(rng, Noise::Jitter, std, 6, n, 2, dt);
  REQUIRE(jitter.positions.sizes() == at::IntArrayRef({6, n, 2}));
  CHECK(!jitter.velocities.defined());
  CHECK(jitter.positions.slice(0, 0, 5).abs().max().item<float>() == 0);
  CHECK(jitter.positions[5].std().item<double>() == Approx(std).epsilon(0.02));

  // GNS: 6 frames -> 5 velocities; each increment has std / sqrt(5), the last velocity's noise has std.
  const auto walk = dmcf::train::draw_noise(rng, Noise::RandomWalk, std, 6, n, 2, dt);
  const at::Tensor x = walk.positions.to(at::kDouble);
  CHECK(x[0].abs().max().item<double>() == 0);  // the oldest frame stays exact
  const at::Tensor w = x.slice(0, 1) - x.slice(0, 0, 5);          // velocity noise w_1..w_5 (per step)
  const at::Tensor u = w.slice(0, 1) - w.slice(0, 0, 4);          // increments u_2..u_5
  CHECK(w[0].std().item<double>() == Approx(std / std::sqrt(5.0)).epsilon(0.02));
  for (int k = 0; k < 4; ++k) CHECK(u[k].std().item<double>() == Approx(std / std::sqrt(5.0)).epsilon(0.02));
  CHECK(w[4].std().item<double>() == Approx(std).epsilon(0.02));
  CHECK((walk.velocities.to(at::kDouble) * dt - w[4]).abs().max().item<double>() < 1e-9);

  // On a state, the velocities stay the last backward difference of the noisy positions.
  dmcf::SceneState st;
  st.previous = at::rand({5, n, 2});
  st.positions = at::rand({n, 2});
  st.velocities = (st.positions - st.previous[4]) / dt;
  dmcf::train::add_noise(st, walk);
  CHECK(((st.positions - st.previous[4]) / dt - st.velocities).abs().max().item<float>() < 1e-2);  // ~1e-5 relative
  // One input frame (DMCF read with GNS noise): the position moves by w, the velocity by w / dt.
  const auto one = dmcf::train::draw_noise(rng, Noise::RandomWalk, std, 1, n, 2, dt);
  CHECK(((one.positions[0] - one.velocities * dt).abs().max().item<float>()) < 1e-9);
  CHECK(one.positions[0].std().item<double>() == Approx(std).epsilon(0.02));
}

TEST_CASE("gns: statistics left out of the config come from the data set's metadata", "[train]") {
  dmcf::data::Metadata md;
  md.vel_mean = {1e-5, -2e-5};
  md.vel_std = {1.25e-3, 2.5e-3};
  md.acc_mean = {0, -6.1e-5};
  md.acc_std = {2e-4, 3e-4};
  const std::string gns = "model: {name: gns, dim: 2, vel_std: [1, 2]}\n";
  const auto c = dmcf::train::with_dataset_statistics(dmcf::config::parse_config(gns, "g.yaml"), md);
  CHECK(c.model.gns.vel_std == std::vector<double>{1, 2});  // given: kept
  CHECK(c.model.gns.vel_mean == md.vel_mean);
  CHECK(c.model.gns.acc_mean == md.acc_mean);
  CHECK(c.model.gns.acc_std == md.acc_std);
  // Through the effective config text, which the run directory and the model file keep.
  CHECK(dmcf::config::parse_config(c.text, "effective").model.gns.acc_std == md.acc_std);
  // Statistics of another dimension are not used; other models are not touched.
  md.acc_std = {1, 2, 3};
  CHECK(dmcf::train::with_dataset_statistics(dmcf::config::parse_config(gns, "g.yaml"), md).model.gns.acc_std.empty());
  const auto d = dmcf::train::with_dataset_statistics(dmcf::config::parse_config(std::string(kModel), "d.yaml"), md);
  CHECK(d.text == dmcf::config::parse_config(std::string(kModel), "d.yaml").text);
}

TEST_CASE("a training step's gradient equals float64 central differences", "[train]") {
  at::manual_seed(3);
  const auto cfg = dmcf::config::parse_config(kModel, "tiny");
  auto model = std::dynamic_pointer_cast<dmcf::DmcfImpl>(dmcf::build_model(cfg));
  model->to(at::kDouble);
  for (auto& p : model->parameters()) p.data().mul_(4);  // make the corrections matter
  // A scene in float64: a jittered 5x5 block above a floor of boundary points, falling for 4 frames.
  dmcf::scene::Scene s;
  s.name = "fd";
  s.dim = 2;
  s.dt = 0.0025;
  const at::Tensor block = at::stack(at::meshgrid({at::arange(5), at::arange(5)}, "ij"), -1).reshape({-1, 2}).to(at::kDouble);
  const at::Tensor x0 = block * 0.05 + 0.3 + 0.01 * at::rand(block.sizes(), at::kDouble);
  std::vector<at::Tensor> frames;
  for (int t = 0; t < 4; ++t) frames.push_back(x0 + at::tensor({0.002 * t, -0.003 * t * t}, at::kDouble));
  s.positions = at::stack(frames);
  s.velocities = at::zeros_like(s.positions);
  s.velocities.slice(0, 1) = (s.positions.slice(0, 1) - s.positions.slice(0, 0, 3)) / s.dt;
  s.first_frame = 1;
  s.boundary = at::stack({at::linspace(0.2, 0.6, 9, at::kDouble), at::full({9}, 0.25, at::kDouble)}, 1);
  s.boundary_normals = at::tensor({0.0, 1.0}, at::kDouble).expand({9, 2}).contiguous();
  s.gravity = at::tensor({0.0, -9.81}, at::kDouble);
  dmcf::train::Sample sample{&s, 1, 0, 1};
  dmcf::config::TrainConfig c;
  const std::vector<double> weights = {0.5};
  const auto loss = [&] { return dmcf::train::window_loss(*model, sample, weights, {}, c).loss; };
  model->zero_grad();
  loss().backward();
  int checked = 0;
  for (const auto& p : model->named_parameters()) {
    if (p.key() != "conv1_0to0.kernel" && p.key() != "sym_convs.half_kernel" && p.key() != "fluid_dense.weight")
      continue;
    const at::Tensor flat = p.value().data().view({-1}), grad = p.value().grad().view({-1});
    for (int64_t k = 0; k < flat.numel(); k += flat.numel() / 5 + 1) {
      const double h = 1e-6, orig = flat[k].item<double>();
      flat[k] = orig + h;
      const double up = loss().item<double>();
      flat[k] = orig - h;
      const double down = loss().item<double>();
      flat[k] = orig;
      const double fd = (up - down) / (2 * h), g = grad[k].item<double>();
      INFO(p.key() << "[" << k << "] autograd " << g << " fd " << fd);
      CHECK(std::abs(g - fd) <= 1e-5 * std::max(1.0, std::abs(fd)) + 1e-7);
      ++checked;
    }
  }
  CHECK(checked >= 12);
}

TEST_CASE("dmcf train: the loss decreases, the run directory has config, metrics, checkpoints and model", "[train]") {
  const fs::path cfg = write_config("e2e.yaml",
                                    "  iterations: 40\n  batch_size: 2\n  lr: 3e-3\n  lr_boundaries: []\n"
                                    "  window: [2]\n  window_boundaries: []\n  wmax: [0]\n  wmax_boundaries: []\n"
                                    "  checkpoint_every: 20\n  validate_every: 20\n  validation_steps: 5\n"
                                    "  noise_std: 0\n");
  const fs::path run = temp("run-e2e");
  fs::remove_all(run);
  // Corrections at a large scale start far off: the optimiser must bring the loss down within 40 iterations.
  const auto [code, err] = run_dmcf("train --config " + cfg.string() + " --data " + tiny_data() + " --out " +
                                    run.string() + " --threads 2 --set 'model.out_scale=[1e-2, 1e-2, 0]'");
  INFO(err);
  REQUIRE(code == 0);
  CHECK(fs::exists(run / "model"));
  CHECK(fs::exists(run / "checkpoints" / "iter-00000040.pt"));
  CHECK(read(run / "config.yaml").find("path: " + tiny_data()) != std::string::npos);
  const auto rows = csv_rows(run / "metrics.csv");
  REQUIRE(rows.size() == 40);
  double first = 0, last = 0;
  for (int k = 0; k < 8; ++k) first += rows[std::size_t(k)][1], last += rows[rows.size() - 1 - std::size_t(k)][1];
  INFO("mean loss of the first 8 iterations " << first / 8 << ", of the last 8 " << last / 8);
  CHECK(last < 0.5 * first);
  CHECK(!std::isnan(rows[19][7]));  // validation at 20 and 40
  CHECK(std::isnan(rows[18][7]));
  const dmcf::LoadedModel m = dmcf::load_model((run / "model").string());
  CHECK(m.config.train.iterations == 40);
  fs::remove_all(run);
  fs::remove(cfg);
}

TEST_CASE("dmcf train --resume continues bit-exactly", "[train]") {
  const std::string train = "  batch_size: 2\n  window: [1, 2]\n  window_boundaries: [3]\n  wmax: [0, 2]\n"
                            "  wmax_boundaries: [2]\n  checkpoint_every: 3\n  validate_every: 0\n  time_blend: 2\n";
  const fs::path cfg = write_config("resume.yaml", train + "  iterations: 6\n");
  const fs::path whole = temp("run-whole"), parts = temp("run-parts");
  fs::remove_all(whole);
  fs::remove_all(parts);
  const std::string common = " --data " + tiny_data() + " --threads 2 --config " + cfg.string();
  REQUIRE(run_dmcf("train --out " + whole.string() + common).first == 0);
  REQUIRE(run_dmcf("train --out " + parts.string() + common + " --set train.iterations=3").first == 0);
  // Not without --resume, and not with another config.
  CHECK(run_dmcf("train --out " + parts.string() + common).first == 1);
  const auto other = run_dmcf("train --out " + parts.string() + common + " --resume --set train.lr=0.5");
  CHECK(other.first == 1);
  CHECK_THAT(other.second, Catch::Contains("another config"));
  REQUIRE(run_dmcf("train --out " + parts.string() + common + " --resume").first == 0);
  const auto a = dmcf::load_model((whole / "model").string()), b = dmcf::load_model((parts / "model").string());
  for (const auto& p : a.model->named_parameters()) {
    INFO(p.key());
    CHECK(at::equal(p.value(), b.model->named_parameters()[p.key()]));
  }
  CHECK(read(whole / "metrics.csv").size() > 0);
  CHECK(csv_rows(parts / "metrics.csv").size() == 6);
  fs::remove_all(whole);
  fs::remove_all(parts);
  fs::remove(cfg);
}

TEST_CASE("dmcf train: SIGINT writes a checkpoint and exits, a non-finite loss stops naming the iteration", "[train]") {
  const fs::path cfg = write_config("long.yaml", "  iterations: 100000\n  window: [1]\n  window_boundaries: []\n"
                                                 "  wmax: [0]\n  wmax_boundaries: []\n  validate_every: 0\n");
  const fs::path run = temp("run-sigint");
  fs::remove_all(run);
  // The data set is made here, not in the child: a child's copy (exec drops its at-exit cleanup) was left in
  // the temporary folder after each run.
  const std::string data = tiny_data(), out = run.string(), config = cfg.string();
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    std::freopen("/dev/null", "w", stderr);
    execl(DMCF_BINARY, DMCF_BINARY, "train", "--config", config.c_str(), "--data", data.c_str(), "--out", out.c_str(),
          "--threads", "1", static_cast<char*>(nullptr));
    _exit(127);
  }
  for (int k = 0; k < 600 && csv_rows(run / "metrics.csv").size() < 3; ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 130);
  const auto rows = csv_rows(run / "metrics.csv");
  REQUIRE(rows.size() >= 3);
  char name[32];
  std::snprintf(name, sizeof name, "iter-%08d.pt", int(rows.back()[0]));
  CHECK(fs::exists(run / "checkpoints" / name));
  CHECK(!fs::exists(run / "model"));
  fs::remove_all(run);

  const auto nan = run_dmcf("train --config " + cfg.string() + " --data " + tiny_data() + " --out " + run.string() +
                            " --set train.loss_fac=1e308 --set train.iterations=3");
  CHECK(nan.first == 1);
  CHECK_THAT(nan.second, Catch::Contains("iteration 1: the loss") && Catch::Contains("not finite"));
  CHECK(!fs::exists(run / "model"));
  fs::remove_all(run);
  fs::remove(cfg);
}

TEST_CASE("train config: unknown keys name the nearest valid key, --set overrides and is checked", "[train]") {
  const std::string text = std::string(kModel) + "train:\n  iteratons: 5\n";
  CHECK_THROWS_WITH(dmcf::config::parse_config(text, "c.yaml"),
                    Catch::Contains("c.yaml:11: unknown key 'train.iteratons'; the nearest valid key is 'iterations'"));
  const auto c = dmcf::config::parse_config(std::string(kModel), "c.yaml", {"train.iterations=7", "train.window=[2, 4]",
                                                                          "train.window_boundaries=[10]"});
  CHECK(c.train.iterations == 7);
  CHECK(c.train.window.values == std::vector<double>{2, 4});
  CHECK(dmcf::config::parse_config(c.text, "effective").train.iterations == 7);  // the effective config
  CHECK_THROWS_WITH(dmcf::config::parse_config(std::string(kModel), "c.yaml", {"train.lr=-1"}),
                    Catch::Contains("train.lr") && Catch::Contains("> 0"));
  CHECK_THROWS_WITH(dmcf::config::parse_config(std::string(kModel), "c.yaml", {"train.batchsize=2"}),
                    Catch::Contains("nearest valid key is 'batch_size'"));
  CHECK_THROWS_WITH(dmcf::config::parse_config(std::string(kModel), "c.yaml", {"train.window=[2, 4, 8]"}),
                    Catch::Contains("one value more than window_boundaries"));
  CHECK(c.train.noise == dmcf::config::TrainConfig::Noise::Jitter);
  CHECK(dmcf::config::parse_config(std::string(kModel), "c.yaml", {"train.noise=random_walk"}).train.noise ==
        dmcf::config::TrainConfig::Noise::RandomWalk);
  CHECK_THROWS_WITH(dmcf::config::parse_config(std::string(kModel), "c.yaml", {"train.noise=gaussian"}),
                    Catch::Contains("train.noise") && Catch::Contains("jitter or random_walk"));
  CHECK_THROWS_WITH(dmcf::config::parse_config(std::string(kModel), "c.yaml", {"iterations"}),
                    Catch::Contains("expected key.path=value"));
}
