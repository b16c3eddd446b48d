#include "eval/rollout.h"

#include <ATen/ATen.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numeric>
#include <random>
#include <stdexcept>

#include "data/dataset.h"
#include "data/rollout_file.h"
#include "output/progress.h"

namespace fs = std::filesystem;

namespace dmcf::eval {

scene::SceneOptions scene_options(const NamedModel& model, const RolloutOptions& options) {
  scene::SceneOptions so;
  so.gravity = model.gravity;
  so.dim = model.model->dim();
  so.dt = model.model->dt();
  so.replace_dt = options.dt;
  return so;
}

std::vector<scene::Scene> load_scenes(const std::string& path, const std::string& split,
                                      const scene::SceneOptions& options) {
  const data::DataSet ds = data::open_dataset(path);
  std::error_code ec;
  const bool one_file = fs::is_regular_file(path, ec) && ds.splits.size() == 1;
  const std::string name = !split.empty() ? split : one_file ? ds.splits[0].name : "test";
  return scene::load_split(ds, name, options);
}

void check_scenes(const StepModel& model, const std::string& name, const std::vector<scene::Scene>& scenes) {
  for (const auto& s : scenes) scene::check_compatible(model, scene::info_of(s), name, /*any_dt=*/true);
  if (scenes.empty()) return;
  if (const std::string m = scene::dt_mismatch(model, scene::info_of(scenes[0]), name); !m.empty())
    std::fprintf(stderr, "warning: %s; rolling out with the model's step\n", m.c_str());
}

int64_t start_frame(const scene::Scene& scene, int input_frames) {
  return std::max<int64_t>(scene.first_frame, input_frames - 1);
}

void check_options(const RolloutOptions& o, const std::vector<scene::Scene>& scenes) {
  for (int64_t k : o.trajectories)
    if (k < 0 || k >= int64_t(scenes.size()))
      throw std::invalid_argument("--trajectories: index " + std::to_string(k) + " is out of range: the split has " +
                                  std::to_string(scenes.size()) + " trajectories (0.." +
                                  std::to_string(scenes.size() - 1) + ")");
  if (o.steps == 0 || o.steps < -1)
    throw std::invalid_argument("--steps: expected an integer >= 1, got " + std::to_string(o.steps));
  if (!o.gravity.empty() && !scenes.empty() && int(o.gravity.size()) != scenes[0].dim)
    throw std::invalid_argument("--gravity: expected " + std::to_string(scenes[0].dim) + " components for " +
                                std::to_string(scenes[0].dim) + "D data, got " + std::to_string(o.gravity.size()));
  if (!(o.noise_percent >= 0) || !std::isfinite(o.noise_percent))
    throw std::invalid_argument("--noise: expected a percentage >= 0, got " + std::to_string(o.noise_percent));
  if (!(o.subsample > 0 && o.subsample <= 1))
    throw std::invalid_argument("--subsample: expected a fraction in (0, 1], got " + std::to_string(o.subsample));
}

std::vector<Rollout> rollout(StepModel& model, const std::vector<scene::Scene>& scenes, const RolloutOptions& o,
                             const std::string& label) {
  check_options(o, scenes);
  at::NoGradGuard no_grad;
  std::vector<int64_t> selected = o.trajectories;
  if (selected.empty()) {
    selected.resize(scenes.size());
    std::iota(selected.begin(), selected.end(), int64_t(0));
  }
  const int h = model.input_frames();
  std::vector<int64_t> steps;
  for (int64_t k : selected) {
    const auto& s = scenes[std::size_t(k)];
    const int64_t t0 = start_frame(s, h);
    const int64_t left = s.frames() - 1 - t0;
    if (o.steps < 0 && left < 1)
      throw std::runtime_error(s.name + ": " + std::to_string(s.frames()) + " frames leave nothing to predict after frame " +
                               std::to_string(t0) + " (the first frame this model can start from)");
    if (left < 0)
      throw std::runtime_error(s.name + ": " + std::to_string(s.frames()) + " frames; the model needs frame " +
                               std::to_string(t0) + " to start from");
    steps.push_back(o.steps < 0 ? left : o.steps);
  }
  const uint64_t total = uint64_t(std::accumulate(steps.begin(), steps.end(), int64_t(0)));
  output::Progress progress(o.progress, output::Progress::Unit::items, "frames");
  uint64_t done = 0;

  std::vector<Rollout> out;
  for (std::size_t q = 0; q < selected.size(); ++q) {
    const auto& s = scenes[std::size_t(selected[q])];
    const int64_t t0 = start_frame(s, h), T = steps[q] + 1, n = s.particles(), dim = s.dim;
    std::mt19937_64 rng(o.seed * 0x9E3779B97F4A7C15ull + uint64_t(selected[q]));

    // The fluid particles kept (all, or a random fraction), in the data's order.
    std::vector<int64_t> kept(static_cast<std::size_t>(n));
    std::iota(kept.begin(), kept.end(), int64_t(0));
    if (o.subsample < 1) {
      std::shuffle(kept.begin(), kept.end(), rng);
      kept.resize(std::size_t(std::max<int64_t>(1, std::llround(o.subsample * double(n)))));
      std::sort(kept.begin(), kept.end());
    }
    const at::Tensor keep = at::tensor(kept, at::kLong);

    // Output rows: the non-fluid particles and the kept fluid ones, in the data's order.
    const int64_t n_all = s.all_positions.size(1);
    std::vector<uint8_t> fluid(std::size_t(n_all), 0), row(std::size_t(n_all), 1);
    const auto fi = s.fluid_index.accessor<int64_t, 1>();
    for (int64_t k = 0; k < n; ++k) row[std::size_t(fi[k])] = 0;
    for (int64_t k : kept) row[std::size_t(fi[k])] = 1, fluid[std::size_t(fi[k])] = 1;
    std::vector<int64_t> rows, out_fluid;
    for (int64_t i = 0; i < n_all; ++i)
      if (row[std::size_t(i)]) {
        if (fluid[std::size_t(i)]) out_fluid.push_back(int64_t(rows.size()));
        rows.push_back(i);
      }
    const at::Tensor rows_t = at::tensor(rows, at::kLong), fluid_rows = at::tensor(out_fluid, at::kLong);

    Rollout r;
    r.group = s.name.substr(s.name.rfind('/') + 1);
    r.start = t0;
    r.particle_type = s.particle_type.index_select(0, rows_t);
    r.fluid = at::tensor(std::vector<uint8_t>(std::size_t(rows.size()), 0), at::kByte).index_fill_(0, fluid_rows, 1);
    r.boundary = s.boundary;
    r.gravity = o.gravity.empty() ? s.gravity : at::tensor(o.gravity, at::kDouble).to(at::kFloat);
    // Non-fluid particles follow the ground truth (their last frame once the data ends).
    const at::Tensor frames = at::clamp_max(at::arange(t0, t0 + T, at::kLong), s.frames() - 1);
    r.position = s.all_positions.index_select(0, frames).index_select(1, rows_t).contiguous();
    if (t0 + T <= s.frames()) r.ground_truth = r.position.clone();

    SceneState st = s.state(t0, h);
    st.positions = st.positions.index_select(0, keep);
    st.velocities = st.velocities.index_select(0, keep);
    if (st.previous.defined()) st.previous = st.previous.index_select(1, keep);
    st.gravity = r.gravity;
    if (o.noise_percent > 0) {
      std::normal_distribution<double> normal(0.0, o.noise_percent / 100 * (o.particle_radius > 0 ? o.particle_radius : model.radius() / 2));
      std::vector<float> offsets(kept.size() * std::size_t(dim));
      for (auto& v : offsets) v = float(normal(rng));
      const at::Tensor offset = at::tensor(offsets, at::kFloat).view({int64_t(kept.size()), dim});
      st.positions = st.positions + offset;
      if (st.previous.defined()) st.previous = st.previous + offset;
    }
    st = on_device(st, o.device);
    const double scale = std::pow(1.0 / o.subsample, 1.0 / double(dim));
    const auto scaled = [&](SceneState x) {
      x.positions = x.positions / scale;
      x.velocities = x.velocities / scale;
      if (x.previous.defined()) x.previous = x.previous / scale;
      x.gravity = x.gravity / scale;
      x.boundary = x.boundary / scale;
      return x;
    };

    bool finite = true;
    for (int64_t f = 1; f < T; ++f) {
      StepResult step = model.step(scale == 1 ? st : scaled(st));
      if (scale != 1) {
        step.positions = step.positions * scale;
        step.velocities = step.velocities * scale;
      }
      st = scene::advance(st, step);
      r.position[f].index_copy_(0, fluid_rows, st.positions.to(at::kCPU, at::kFloat));
      if (finite && !at::isfinite(st.positions).all().item<bool>()) {
        finite = false;
        std::fprintf(stderr, "%s: %s: non-finite positions from frame %lld on\n", label.c_str(), s.name.c_str(),
                     static_cast<long long>(f));
      }
      progress.update(label, ++done, total, s.name);
    }
    out.push_back(std::move(r));
  }
  progress.finish();
  return out;
}

void write_rollout_file(const std::string& path, const std::vector<Rollout>& rollouts, double dt, int dim,
                        const std::string& model_name) {
  std::vector<at::Tensor> arrays;  // contiguous copies in the file's types, alive while the records point at them
  const auto array = [&](const at::Tensor& t, at::ScalarType type) {
    arrays.push_back(t.to(type).contiguous());
    return arrays.back().data_ptr();
  };
  std::vector<data::RolloutRecord> records;
  for (const auto& r : rollouts) {
    data::RolloutRecord rec;
    rec.group = r.group;
    rec.frames = std::size_t(r.position.size(0));
    rec.particles = std::size_t(r.position.size(1));
    rec.boundary_points = std::size_t(r.boundary.size(0));
    rec.position = static_cast<const float*>(array(r.position, at::kFloat));
    if (r.ground_truth.defined()) rec.ground_truth = static_cast<const float*>(array(r.ground_truth, at::kFloat));
    rec.particle_type = static_cast<const std::int64_t*>(array(r.particle_type, at::kLong));
    rec.fluid = static_cast<const std::uint8_t*>(array(r.fluid, at::kByte));
    rec.boundary = static_cast<const float*>(array(r.boundary, at::kFloat));
    records.push_back(rec);
  }
  data::write_rollout_file(path, records, dt, dim, model_name);
}

}  // namespace dmcf::eval
