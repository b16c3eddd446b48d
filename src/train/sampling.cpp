// Sampling for `dmcf train`: the samples and batches of an iteration, their clips read ahead on a background
// thread within the frame budget, and the input noise.
#include "train/trainer.h"

#include <ATen/ATen.h>

#include <algorithm>
#include <cmath>
#include <future>
#include <stdexcept>

#include <unistd.h>

namespace dmcf::train {

Sample draw_sample(std::mt19937_64& rng, const std::vector<scene::TrajectoryInfo>& trajectories, int64_t wmax,
                   int64_t window, int input_frames) {
  using Info = scene::TrajectoryInfo;
  const auto lowest = [&](const Info& s) { return std::max<int64_t>(s.first_frame, input_frames - 1); };
  std::vector<std::size_t> fit;
  const Info* shortest = nullptr;
  for (std::size_t k = 0; k < trajectories.size(); ++k) {
    const Info& s = trajectories[k];
    if (s.frames - 1 - lowest(s) >= window) fit.push_back(k);
    if (!shortest || s.frames < shortest->frames) shortest = &s;
  }
  if (fit.empty())
    throw std::runtime_error("no training trajectory is long enough for a window of " + std::to_string(window) +
                             " steps (" + shortest->name + " has " + std::to_string(shortest->frames) + " frames)");
  Sample s;
  s.trajectory = fit[std::uniform_int_distribution<std::size_t>(0, fit.size() - 1)(rng)];
  const Info& t = trajectories[s.trajectory];
  s.window = window;
  const int64_t lo = lowest(t), room = t.frames - 1 - lo - window;
  s.pre_steps = std::uniform_int_distribution<int64_t>(0, std::min(wmax, room))(rng);
  s.start = std::uniform_int_distribution<int64_t>(lo, t.frames - 1 - window - s.pre_steps)(rng);
  return s;
}

std::pair<int64_t, int64_t> sample_frames(const Sample& s, int input_frames) {
  return {s.start - input_frames + 1, s.start + s.pre_steps + s.window + 1};
}

InputNoise draw_noise(std::mt19937_64& rng, config::TrainConfig::Noise kind, double std, int frames, int64_t n,
                      int64_t dim, double dt) {
  InputNoise out;
  out.positions = at::zeros({frames, n, dim}, at::kFloat);
  // No noise draws nothing (a normal distribution needs a positive std).
  if (std == 0) {
    if (kind == config::TrainConfig::Noise::RandomWalk) out.velocities = at::zeros({n, dim}, at::kFloat);
    return out;
  }
  float* pos = out.positions.data_ptr<float>();
  const int64_t frame = n * dim;
  if (kind == config::TrainConfig::Noise::Jitter) {
    std::normal_distribution<float> normal(0.f, float(std));
    for (float *p = pos + (frames - 1) * frame, *e = p + frame; p != e; ++p) *p = normal(rng);
    return out;
  }
  const int steps = std::max(frames - 1, 1);
  std::normal_distribution<float> normal(0.f, float(std / std::sqrt(double(steps))));
  std::vector<float> w(std::size_t(frame), 0.f), x(std::size_t(frame), 0.f);
  for (int k = 1; k <= steps; ++k) {
    for (int64_t i = 0; i < frame; ++i) {
      w[std::size_t(i)] += normal(rng);
      x[std::size_t(i)] += w[std::size_t(i)];
    }
    // With one input frame the walk's start is the implied previous frame, so its end lands on frame 0.
    std::copy(x.begin(), x.end(), pos + (frames == 1 ? 0 : k) * frame);
  }
  out.velocities = at::from_blob(w.data(), {n, dim}, at::kFloat).div(dt);
  return out;
}

std::vector<BatchItem> draw_batch(const config::TrainConfig& c, int64_t iteration,
                                  const std::vector<scene::TrajectoryInfo>& trajectories, const StepModel& model) {
  std::seed_seq seq{static_cast<uint64_t>(c.seed), static_cast<uint64_t>(iteration)};
  std::mt19937_64 rng(seq);
  const auto window = static_cast<int64_t>(c.window.at(iteration)), wmax = static_cast<int64_t>(c.wmax.at(iteration));
  const double noise_std = c.noise_std.value_or(0.05 * model.radius());
  std::vector<BatchItem> batch(static_cast<std::size_t>(c.batch_size));
  for (BatchItem& item : batch) {
    item.sample = draw_sample(rng, trajectories, wmax, window, model.input_frames());
    const scene::TrajectoryInfo& t = trajectories[item.sample.trajectory];
    item.noise = draw_noise(rng, c.noise, noise_std, model.input_frames(), t.particles, t.dim, model.dt());
    if (c.rotation_augmentation) {
      const double a = std::uniform_real_distribution<double>(0, 2 * M_PI)(rng);
      item.rotation = at::tensor({std::cos(a), 0.0, std::sin(a), 0.0, 1.0, 0.0, -std::sin(a), 0.0, std::cos(a)},
                                 at::kFloat).view({3, 3});
    }
  }
  return batch;
}

struct BatchLoader::Pending {
  int64_t iteration;
  std::future<std::vector<Item>> items;
};

BatchLoader::BatchLoader(const config::TrainConfig& c, const scene::SceneSource& source, const StepModel& model,
                         int rank, int world)
    : c_(c), source_(source), model_(model), rank_(rank), world_(world) {}

BatchLoader::~BatchLoader() {
  if (pending_) pending_->items.wait();
}

std::vector<BatchLoader::Item> BatchLoader::load(int64_t iteration) const {
  std::vector<BatchItem> batch = draw_batch(c_, iteration, source_.trajectories(), model_);
  std::vector<Item> items;
  for (std::size_t b = std::size_t(rank_); b < batch.size(); b += std::size_t(world_)) {
    Item x{std::move(batch[b]), {}};
    Sample& s = x.item.sample;
    const auto [first, end] = sample_frames(s, model_.input_frames());
    x.clip = source_.clip(s.trajectory, first, end);
    s.scene = x.clip.scene.get();
    s.start -= x.clip.offset;
    items.push_back(std::move(x));
  }
  return items;
}

std::vector<BatchLoader::Item> BatchLoader::take(int64_t iteration, int64_t last) {
  std::unique_ptr<Pending> ready = std::move(pending_);
  std::vector<Item> items = ready && ready->iteration == iteration ? ready->items.get() : load(iteration);
  if (iteration + 1 < last)
    pending_ = std::make_unique<Pending>(
        Pending{iteration + 1, std::async(std::launch::async, [this, next = iteration + 1] { return load(next); })});
  return items;
}

std::shared_ptr<scene::FrameCache> frame_cache(const config::DataConfig& d, int local_ranks) {
  if (d.cache_mb == config::DataConfig::kCacheAll) return nullptr;
  const uint64_t memory = uint64_t(sysconf(_SC_PHYS_PAGES)) * uint64_t(sysconf(_SC_PAGE_SIZE));
  const uint64_t machine = d.cache_mb ? uint64_t(*d.cache_mb) << 20 : memory / 4;
  return std::make_shared<scene::FrameCache>(machine / uint64_t(std::max(1, local_ranks)));
}

void add_noise(SceneState& state, const InputNoise& noise) {
  if (!noise.positions.defined()) return;
  const int64_t frames = noise.positions.size(0);
  state.positions = state.positions + noise.positions[frames - 1];
  if (frames > 1) state.previous = state.previous + noise.positions.slice(0, 0, frames - 1);
  if (noise.velocities.defined()) state.velocities = state.velocities + noise.velocities;
}

}  // namespace dmcf::train
