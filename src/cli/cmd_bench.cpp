// `dmcf bench --model M | --config C ...`: ms per frame of a model (median of repeated steps after warm-up, no
// gradient) and of the SPH solver on the same generated scene, side by side.
//
// The scene, per fluid particle count N: a block of fluid on the lattice at --spacing (default radius() / 2,
// the spacing when the finest search radius is twice it; WBC-SPH data have dx = radius()), resting in the
// lower corner of a square (cubic) tank, under gravity. The model reads the tank's surface samples as its
// boundary (~1200 of them); the SPH solver runs the same tank with its wall layers.
#include <torch/cuda.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "cli/arguments.h"
#include "cli/commands.h"
#include "cli/common_flags.h"
#include "config/config.h"
#include "model_file/model_file.h"
#include "runtime/compute.h"
#include "runtime/device.h"
#include "sph/solver.h"

namespace dmcf::cli {
namespace {

// The usage before --device's line (kDeviceHelp) and after it.
const char* const kUsage =
    "usage: dmcf bench (--model M | --config C) [--particles N[,N...]] [--steps K] [--sph-frames F]\n"
    "                  [--threads T] [--spacing DX] [--precision P] [--device D]\n"
    "  --model M         a model file (dmcf init, import-tf, train)\n"
    "  --config C        a model config: the model with random weights\n"
    "  --particles N,..  fluid particle counts, default 2304,15000 (the WaterRamps and WBC-SPH sizes)\n"
    "  --steps K         timed model steps per size (median reported), default 10\n"
    "  --sph-frames F    timed SPH frames per size (median reported), default 5; 0 skips the solver\n"
    "  --threads T       CPU threads, default 2\n"
    "  --spacing DX      particle spacing of the scene in m, default half the model's finest search radius\n"
    "  --precision P     float32 (default) or bfloat16 products in the convolutions (CPUs with AVX512-BF16)\n";
const char* const kUsageEnd =
    "Prints ms per frame of the model and of the SPH solver (frames of the model's dt) and their ratio.\n";

// Median of fn's wall time in ms over `reps` runs after `warmup` runs; on a GPU each run ends when its kernels
// have finished.
template <typename F>
double median_ms(F&& fn, int warmup, int reps, c10::Device device = c10::kCPU) {
  const auto run = [&] {
    fn();
    if (device.is_cuda()) torch::cuda::synchronize(device.index());
  };
  for (int i = 0; i < warmup; ++i) run();
  std::vector<double> t;
  for (int i = 0; i < reps; ++i) {
    const auto a = std::chrono::steady_clock::now();
    run();
    t.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a).count());
  }
  std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
  return t[t.size() / 2];
}

// The tank: side = max(the length that carries ~1200 surface samples, twice the fluid block's width).
sph::Scene tank_scene(int dim, long n, double dx) {
  const long cols = std::max(1L, static_cast<long>(std::ceil(std::pow(double(n), 1.0 / dim) - 1e-9)));
  const long layers = (n + cols * (dim == 3 ? cols : 1) - 1) / (cols * (dim == 3 ? cols : 1));
  const long side = std::max(dim == 2 ? 300L : 14L, 2 * cols);
  sph::Scene s;
  s.name = "bench";
  s.dim = dim;
  for (int a = 0; a < dim; ++a) s.domain[a] = {0, double(side) * dx};
  s.gravity[1] = -9.81;
  sph::Shape block;
  for (int a = 0; a < dim; ++a) block.half[a] = 0.5 * dx * double(a == 1 ? layers : cols);  // y is up
  block.center = block.half;
  s.fluids.push_back({block, {}});
  return s;
}

at::Tensor as_tensor(const std::vector<double>& v, int dim) {
  return at::tensor(v, at::kDouble).view({-1, dim}).to(at::kFloat);
}

struct Row {
  long fluid, boundary;
  double model_ms, sph_ms;
};

Row bench_size(StepModel& model, long n, double dx, int steps, int sph_frames, c10::Device device) {
  const int dim = model.dim();
  const sph::Scene scene = tank_scene(dim, n, dx);
  sph::SolverParams params;
  params.dx = dx;
  const sph::ParticleSetup setup = sph::sample_scene(scene, dx, params.wall_layers);
  SceneState s;
  s.positions = as_tensor(setup.fluid, dim);
  s.velocities = at::zeros_like(s.positions);
  // A model that reads earlier frames (gns) sees the block at rest through them.
  if (model.input_frames() > 1) s.previous = s.positions.unsqueeze(0).repeat({model.input_frames() - 1, 1, 1});
  s.gravity = at::tensor(std::vector<double>(scene.gravity.begin(), scene.gravity.begin() + dim)).to(at::kFloat);
  s.boundary = as_tensor(setup.boundary, dim);
  s.boundary_normals = as_tensor(setup.boundary_normal, dim);
  Row r{s.positions.size(0), s.boundary.size(0), 0, NAN};
  s = on_device(s, device);
  {
    torch::NoGradGuard no_grad;
    r.model_ms = median_ms([&] { model.step(s); }, 2, steps, device);
  }
  if (sph_frames > 0) {
    sph::Simulation sim(scene, params);
    r.sph_ms = median_ms([&] { sim.advance(model.dt()); }, 2, sph_frames);
  }
  return r;
}

}  // namespace

int cmd_bench(const Args& args) {
  std::string model_path, config_path;
  std::vector<long> counts;
  long steps = 10, sph_frames = 5, threads = 2;
  std::string precision = "float32", device_spec = "auto";
  double spacing = 0;
  ArgParser p("dmcf bench", std::string(kUsage) + kDeviceHelp + kUsageEnd);
  p.value("--model", &model_path).value("--config", &config_path).custom("--particles", [&](const std::string& v) {
    for (const auto& n : split_list(v)) counts.push_back(to_integer<long>(n, 1));
  });
  p.integer("--steps", &steps, 1L).integer("--sph-frames", &sph_frames, 0L).integer("--threads", &threads, 1L);
  p.real("--spacing", &spacing, 0, true);
  add_precision_flag(p, precision);
  add_device_flag(p, device_spec);
  if (const auto code = p.parse(args)) return *code;
  const c10::Device device = resolve_device(device_spec);
  if (model_path.empty() == config_path.empty()) return p.fail("give one of --model and --config");
  if (counts.empty()) counts = {2304, 15000};
  configure_compute(static_cast<int>(threads), precision);
  ModelPtr model;
  std::string name;
  if (!model_path.empty()) {
    model = load_model(model_path).model;
    name = model_path;
  } else {
    torch::manual_seed(0);
    model = build_model(config::load_config(config_path));
    name = config_path + " (random weights)";
  }
  model->to(device);
  model->eval();
  const double dx = spacing > 0 ? spacing : model->radius() / 2;
  std::printf("%s: %dD, spacing %g, dt %g s; model on %s, %ld threads, %s products; median of %ld model steps "
              "and %ld SPH frames\n\n",
              name.c_str(), model->dim(), dx, model->dt(), device.str().c_str(), threads, precision.c_str(), steps,
              sph_frames);
  std::printf("| fluid | boundary | model ms/frame | SPH ms/frame | model/SPH |\n|---|---|---|---|---|\n");
  for (const long n : counts) {
    const Row r = bench_size(*model, n, dx, static_cast<int>(steps), static_cast<int>(sph_frames), device);
    if (sph_frames > 0)
      std::printf("| %ld | %ld | %.1f | %.1f | %.3f |\n", r.fluid, r.boundary, r.model_ms, r.sph_ms,
                  r.model_ms / r.sph_ms);
    else
      std::printf("| %ld | %ld | %.1f | - | - |\n", r.fluid, r.boundary, r.model_ms);
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace dmcf::cli
