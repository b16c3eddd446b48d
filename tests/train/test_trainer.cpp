// The trainer (dmcf.md 3): schedules against hand tables, the loss, the pre-rollout's early stop, the samples'
// frames, the window loss's targets (a free fall) and weights, a training step's gradient against float64
// central differences, and `dmcf train` runs: the loss decreases, metrics.csv follows the schedules and each
// iteration replays from its checkpoint, resume equals an uninterrupted run, SIGINT writes a checkpoint, a
// non-finite loss stops, config errors name the key.
#include <ATen/ATen.h>
#include <catch2/catch.hpp>
#include <sys/wait.h>
#include <torch/torch.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>
#include <tuple>

#include "config/config.h"
#include "data/dataset.h"
#include "models/dmcf.h"
#include "model_file/model_file.h"
#include "scene/scene.h"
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

// A free fall integrated exactly as the models advect (semi-implicit Euler: v += dt g, x += dt v), so that a
// model with zero corrections reproduces it frame by frame: a 4x4 block at spacing 0.05, no boundary.
dmcf::scene::Scene free_fall(int64_t frames) {
  dmcf::scene::Scene s;
  s.name = "free-fall";
  s.dim = 2;
  s.dt = 0.0025;
  s.gravity = at::tensor({0.0, -9.81}, at::kDouble);
  at::Tensor x = at::stack(at::meshgrid({at::arange(4), at::arange(4)}, "ij"), -1).reshape({-1, 2}).to(at::kDouble) *
                     0.05 + 0.4;
  at::Tensor v = at::tensor({2.0, 1.0}, at::kDouble).expand({16, 2}).contiguous();
  std::vector<at::Tensor> xs, vs;
  for (int64_t t = 0; t < frames; ++t) {
    xs.push_back(x);
    vs.push_back(v);
    v = v + s.dt * s.gravity;
    x = x + s.dt * v;
  }
  s.positions = at::stack(xs).to(at::kFloat);
  s.velocities = at::stack(vs).to(at::kFloat);
  s.gravity = s.gravity.to(at::kFloat);
  s.boundary = at::zeros({0, 2});
  s.boundary_normals = at::zeros({0, 2});
  return s;
}

// Reads a checkpoint's parameters (and Adam's state, when given an optimizer) into the model.
void load_checkpoint(const fs::path& path, dmcf::StepModel& model, torch::optim::Adam* optimizer = nullptr) {
  torch::serialize::InputArchive archive, params, state;
  archive.load_from(path.string());
  archive.read("model", params);
  model.load(params);
  if (!optimizer) return;
  archive.read("optimizer", state);
  optimizer->load(state);
}

}  // namespace

TEST_CASE("train schedules: learning rate, window, fade-in weights and Wmax against hand tables", "[train]") {
  const dmcf::config::TrainConfig c;  // the WBC-SPH reference
  CHECK(c.lr.at(0) == 1e-3);
  CHECK(c.lr.at(19999) == 1e-3);
  CHECK(c.lr.at(20000) == 5e-4);
  CHECK(c.lr.at(44999) == Approx(1e-3 / 32));
  CHECK(c.lr.at(45000) == Approx(1e-3 / 64));
  CHECK(c.lr.at(49999) == Approx(1e-3 / 64));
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
  // std 0 (no noise) is zero offsets of the same shapes, nothing drawn (std::normal_distribution needs std > 0).
  const std::mt19937_64 before = rng;
  const auto none = dmcf::train::draw_noise(rng, Noise::RandomWalk, 0, 6, n, 2, dt);
  CHECK(rng == before);
  CHECK(none.positions.sizes() == at::IntArrayRef({6, n, 2}));
  CHECK(none.positions.abs().max().item<float>() == 0);
  REQUIRE(none.velocities.defined());
  CHECK(none.velocities.abs().max().item<float>() == 0);
  CHECK(dmcf::train::draw_noise(rng, Noise::Jitter, 0, 1, n, 2, dt).positions.abs().max().item<float>() == 0);
}

TEST_CASE("draw_sample: starts, pre-rollouts and windows fit the scene, and every admissible one is drawn", "[train]") {
  // Trajectories of 6, 9 and 12 frames with velocities from frame 1; window 3, Wmax 4, one input frame.
  std::vector<dmcf::scene::TrajectoryInfo> scenes(3);
  for (std::size_t k = 0; k < scenes.size(); ++k) {
    scenes[k].name = "s" + std::to_string(k);
    scenes[k].frames = int64_t(6 + 3 * k);
    scenes[k].first_frame = 1;
  }
  std::mt19937_64 rng(11);
  std::map<std::tuple<std::string, int64_t, int64_t>, int> seen;
  for (int k = 0; k < 6000; ++k) {
    const dmcf::train::Sample s = dmcf::train::draw_sample(rng, scenes, 4, 3, 1);
    REQUIRE(s.trajectory < scenes.size());
    CHECK(s.window == 3);
    CHECK(s.start >= 1);  // the first frame with a velocity
    CHECK(s.pre_steps >= 0);
    CHECK(s.pre_steps <= 4);
    // The last target, frame start + pre_steps + window, is a frame of the scene.
    CHECK(s.start + s.pre_steps + s.window <= scenes[s.trajectory].frames - 1);
    ++seen[{scenes[s.trajectory].name, s.start, s.pre_steps}];
  }
  // Every admissible (start, W) of every scene is drawn: W <= min(Wmax, frames - 1 - 1 - window), start from 1
  // to frames - 1 - window - W (6 frames: W in 0..1; 9: 0..4; 12: 0..4).
  int admissible = 0;
  for (const auto& sc : scenes)
    for (int64_t w = 0; w <= std::min<int64_t>(4, sc.frames - 2 - 3); ++w)
      for (int64_t t = 1; t <= sc.frames - 1 - 3 - w; ++t, ++admissible) {
        INFO(sc.name << " start " << t << " W " << w);
        CHECK(seen.count({sc.name, t, w}) == 1);
      }
  CHECK(int(seen.size()) == admissible);
  // W is uniform on 0..min(Wmax, room) for the scene drawn: the 12-frame scene's W = 0 and W = 4 equally often.
  int w0 = 0, w4 = 0;
  for (const auto& [key, n] : seen) {
    if (std::get<0>(key) != "s2") continue;
    if (std::get<2>(key) == 0) w0 += n;
    if (std::get<2>(key) == 4) w4 += n;
  }
  CHECK(std::abs(w0 - w4) < 0.25 * (w0 + w4) / 2);

  // A window that fills a scene exactly (frames 1..5 of 6 as 1 start + 4 targets) is drawn; one step more is not.
  const std::vector<dmcf::scene::TrajectoryInfo> shortest = {scenes[0]};
  const auto only = dmcf::train::draw_sample(rng, shortest, 4, 4, 1);
  CHECK(only.start == 1);
  CHECK(only.pre_steps == 0);
  // Six input frames (GNS) start at frame 5 at the earliest.
  for (int k = 0; k < 200; ++k) CHECK(dmcf::train::draw_sample(rng, scenes, 0, 1, 6).start >= 5);
  CHECK_THROWS_WITH(dmcf::train::draw_sample(rng, shortest, 0, 5, 1),
                    "no training trajectory is long enough for a window of 5 steps (s0 has 6 frames)");
}

TEST_CASE("window_loss with pre-rollout steps: a zero-correction model follows a free fall, the targets are frames "
          "t+n+1", "[train]") {
  const auto cfg = dmcf::config::parse_config(kModel, "tiny");
  const dmcf::ModelPtr model = dmcf::build_model(cfg);
  for (auto& p : model->parameters()) p.data().zero_();  // no corrections: the step is the advection
  const dmcf::scene::Scene s = free_fall(12);
  dmcf::config::TrainConfig c;
  c.loss_gamma = 1;              // L = fac * mean(|d|^2 + 1e-9): 1e-6 per step when the frames line up
  c.loss_neighbor_scale = 0;
  c.max_density_error = 1e9;     // no early stop
  const double floor = c.loss_fac * 1e-9;
  // One frame apart the loss is 1000 * (dt |v|)^2 ~ 0.03: four orders above the floor.
  const at::Tensor n = at::zeros({16}, at::kLong);
  CHECK(dmcf::train::position_loss(s.positions[6], s.positions[5], n, c).item<double>() > 1e4 * floor);
  for (const auto& [start, pre, window] : std::vector<std::tuple<int64_t, int64_t, int64_t>>{
           {0, 0, 1}, {0, 3, 2}, {2, 4, 3}, {1, 7, 3}}) {
    INFO("start " << start << " pre-rollout " << pre << " window " << window);
    const std::vector<double> weights(std::size_t(window), 1.0);
    const auto wl = dmcf::train::window_loss(*model, {&s, start, pre, window}, weights, {}, c);
    CHECK(wl.pre_steps == pre);
    CHECK(wl.loss.item<double>() == Approx(floor * double(window)).epsilon(0.01));
  }
}

TEST_CASE("window_loss: the loss is the sum of the per-step losses times their weights", "[train]") {
  at::manual_seed(5);
  const auto cfg = dmcf::config::parse_config(kModel, "tiny");
  const dmcf::ModelPtr model = dmcf::build_model(cfg);
  {
    at::NoGradGuard no_grad;
    for (auto& p : model->parameters()) p.mul_(4);  // corrections that differ from step to step
  }
  const dmcf::scene::Scene s = free_fall(12);
  const dmcf::config::TrainConfig c;
  const dmcf::train::Sample sample{&s, 1, 2, 3};
  const auto loss = [&](std::vector<double> w) {
    return dmcf::train::window_loss(*model, sample, w, {}, c).loss.item<double>();
  };
  const double l0 = loss({1, 0, 0}), l1 = loss({0, 1, 0}), l2 = loss({0, 0, 1});
  INFO("per-step losses " << l0 << " " << l1 << " " << l2);
  CHECK(l0 > 0);
  CHECK(l1 > 1.2 * l0);  // the error grows along the rollout
  CHECK(l2 > 1.2 * l1);
  CHECK(loss({0.5, 0.25, 2}) == Approx(0.5 * l0 + 0.25 * l1 + 2 * l2).epsilon(1e-5));
  CHECK(loss({1, 1, 1}) == Approx(l0 + l1 + l2).epsilon(1e-5));
  CHECK(loss({0, 0, 0}) == 0);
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

TEST_CASE("dmcf train: metrics.csv follows every schedule iteration by iteration, and each iteration replays from "
          "its checkpoint", "[train]") {
  const fs::path cfg = write_config("schedules.yaml",
                                    "  iterations: 8\n  batch_size: 2\n  lr_values: [4e-3, 2e-3, 1e-3]\n"
                                    "  lr_boundaries: [3, 6]\n  window: [1, 3]\n  window_boundaries: [4]\n"
                                    "  time_blend: 4\n  wmax: [0, 2, 4]\n  wmax_boundaries: [2, 5]\n"
                                    "  max_density_error: 1e9\n  checkpoint_every: 1\n  keep_checkpoints: 8\n"
                                    "  validate_every: 0\n");
  const fs::path run = temp("run-schedules");
  fs::remove_all(run);
  const auto [code, err] = run_dmcf("train --config " + cfg.string() + " --data " + tiny_data() + " --out " +
                                    run.string() + " --threads 2");
  INFO(err);
  REQUIRE(code == 0);
  // By hand, per 0-based iteration: lr 4e-3 -> 2e-3 at 3 -> 1e-3 at 6; window 1 -> 3 at 4 with steps 2 and 3
  // fading in over 4 iterations (a = (it - 4 + 1) / 4, w = clip(a - k / 2)); Wmax 0 -> 2 at 2 -> 4 at 5.
  struct Row {
    double lr;
    std::vector<double> weights;
    int64_t wmax;
  };
  const std::vector<Row> table = {{4e-3, {1}, 0},           {4e-3, {1}, 0},          {4e-3, {1}, 2},
                                  {2e-3, {1}, 2},           {2e-3, {1, 0.25, 0}, 2}, {2e-3, {1, 0.5, 0}, 4},
                                  {1e-3, {1, 0.75, 0.25}, 4}, {1e-3, {1, 1, 0.5}, 4}};
  const auto rows = csv_rows(run / "metrics.csv");
  REQUIRE(rows.size() == table.size());
  for (std::size_t it = 0; it < table.size(); ++it) {
    INFO("iteration " << it);
    CHECK(rows[it][0] == double(it + 1));
    CHECK(rows[it][2] == Approx(table[it].lr).epsilon(1e-9));
    CHECK(rows[it][3] == double(table[it].weights.size()));
    CHECK(rows[it][4] == double(table[it].wmax));
    CHECK(rows[it][5] <= double(table[it].wmax));
  }

  // Replays each iteration from the state before it (the seeded initial model, then the checkpoints) with the
  // hand table's weights and learning rate: the logged loss and pre-rollout, and the parameters of the next
  // checkpoint, come out.
  const auto config = dmcf::config::load_config((run / "config.yaml").string());
  const dmcf::data::DataSet ds = dmcf::data::open_dataset(tiny_data());
  torch::manual_seed(uint64_t(config.train.seed));
  const dmcf::ModelPtr model = dmcf::build_model(config);
  // The run read its frames from disk on demand; the replay reads the whole split into memory.
  const auto scenes = dmcf::scene::load_split(ds, config.data.train_split, {config.data.gravity, model->dim()});
  std::vector<dmcf::scene::TrajectoryInfo> trajectories;
  for (const auto& s : scenes) trajectories.push_back(dmcf::scene::info_of(s));
  torch::optim::Adam optimizer(model->parameters(), torch::optim::AdamOptions(1).eps(config.train.adam_eps));
  const auto checkpoint = [&](std::size_t done) {
    char name[32];
    std::snprintf(name, sizeof name, "iter-%08d.pt", int(done));
    return run / "checkpoints" / name;
  };
  bool pre_rolled = false;
  for (std::size_t it = 0; it < table.size(); ++it) {
    INFO("iteration " << it);
    if (it > 0) load_checkpoint(checkpoint(it), *model, &optimizer);
    auto batch = dmcf::train::draw_batch(config.train, int64_t(it), trajectories, *model);
    REQUIRE(batch.size() == 2);
    optimizer.zero_grad();
    double loss = 0, pre = 0;
    for (auto& item : batch) {
      item.sample.scene = &scenes[item.sample.trajectory];
      CHECK(item.sample.window == int64_t(table[it].weights.size()));
      CHECK(item.sample.pre_steps <= table[it].wmax);
      const auto wl = dmcf::train::window_loss(*model, item.sample, table[it].weights, item.noise, config.train,
                                               item.rotation);
      CHECK(wl.pre_steps == item.sample.pre_steps);  // no early stop below a density error of 1e9
      (wl.loss / 2.0).backward();
      loss += wl.loss.item<double>() / 2;
      pre += double(wl.pre_steps) / 2;
      pre_rolled = pre_rolled || wl.pre_steps > 0;
    }
    CHECK(rows[it][1] == Approx(loss).epsilon(1e-5));
    CHECK(rows[it][5] == Approx(pre).margin(0.006));
    for (auto& group : optimizer.param_groups())
      static_cast<torch::optim::AdamOptions&>(group.options()).lr(table[it].lr);
    optimizer.step();
    const dmcf::ModelPtr next = dmcf::build_model(config);
    load_checkpoint(checkpoint(it + 1), *next);
    const auto expected = next->named_parameters();
    for (const auto& p : model->named_parameters()) {
      INFO(p.key());
      const at::Tensor e = expected[p.key()];
      CHECK((p.value() - e).abs().max().item<double>() <= 1e-6 * std::max(1.0, e.abs().max().item<double>()));
    }
  }
  CHECK(pre_rolled);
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
  // The rest read from memory (data.cache_mb may change on resume): the sample order depends on the seed and the
  // iteration only.
  REQUIRE(run_dmcf("train --out " + parts.string() + common + " --resume --set data.cache_mb=all").first == 0);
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

TEST_CASE("train config: the learning rate from lr_values and lr_boundaries, or from lr and lr_factor", "[train]") {
  const auto lr = [](std::vector<std::string> set) {
    return dmcf::config::parse_config(std::string(kModel), "c.yaml", set).train.lr;
  };
  // Explicit values (WaterRamps' last one is no halving).
  const auto v = lr({"train.lr_values=[1e-3, 5e-4, 1e-5]", "train.lr_boundaries=[20000, 65000]"});
  CHECK(v.values == std::vector<double>{1e-3, 5e-4, 1e-5});
  CHECK(v.boundaries == std::vector<int64_t>{20000, 65000});
  CHECK(v.at(19999) == 1e-3);
  CHECK(v.at(20000) == 5e-4);
  CHECK(v.at(64999) == 5e-4);
  CHECK(v.at(65000) == 1e-5);
  // lr times lr_factor at each boundary, at the default boundaries unless given.
  CHECK(lr({"train.lr=4e-3", "train.lr_factor=0.25", "train.lr_boundaries=[10, 20]"}).values ==
        std::vector<double>{4e-3, 1e-3, 2.5e-4});
  CHECK(lr({"train.lr=2e-3"}).values == std::vector<double>{2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5, 3.125e-5});
  CHECK(lr({"train.lr_boundaries=[400]"}).values == std::vector<double>{1e-3, 5e-4});
  CHECK(lr({}).values == std::vector<double>{1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5, 3.125e-5, 1.5625e-5});
  CHECK_THROWS_WITH(lr({"train.lr_values=[1e-3, 5e-4]", "train.lr=1e-3", "train.lr_boundaries=[5]"}),
                    Catch::Contains("train.lr") && Catch::Contains("either lr_values or lr and lr_factor"));
  CHECK_THROWS_WITH(lr({"train.lr_values=[1e-3, 5e-4]"}),
                    Catch::Contains("train.lr_values") && Catch::Contains("one value more than lr_boundaries (6)"));
  CHECK_THROWS_WITH(lr({"train.lr_values=[1e-3, 0]", "train.lr_boundaries=[5]"}),
                    Catch::Contains("train.lr_values[1]") && Catch::Contains("> 0"));
  CHECK_THROWS_WITH(lr({"train.lr_boundaries=[5, 3]"}), Catch::Contains("increasing iterations"));
}
