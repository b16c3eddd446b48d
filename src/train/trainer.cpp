#include "train/trainer.h"

#include <ATen/ATen.h>
#include <ATen/core/grad_mode.h>
#include <c10/core/DeviceGuard.h>
#include <torch/optim/adam.h>
#include <torch/serialize.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <sstream>
#include <stdexcept>

#include <unistd.h>

#include "data/dataset.h"
#include "data/progress.h"
#include "models/layers.h"
#include "models/model_file.h"
#include "output/output.h"
#include "runtime/error_line.h"
#include "modules/neighbors.h"

namespace fs = std::filesystem;

namespace dmcf::train {
namespace {

at::Tensor rotate(const at::Tensor& x, const at::Tensor& rotation) {
  return rotation.defined() && x.defined() ? at::matmul(x, rotation.t()) : x;
}

SceneState rotated(SceneState s, const at::Tensor& r) {
  s.positions = rotate(s.positions, r);
  s.velocities = rotate(s.velocities, r);
  s.previous = rotate(s.previous, r);
  s.gravity = rotate(s.gravity.view({1, -1}), r).view({-1});
  s.boundary = rotate(s.boundary, r);
  s.boundary_normals = rotate(s.boundary_normals, r);
  return s;
}

void write_text(const fs::path& path, const std::string& text) {
  output::write_file(path, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    if (!out.flush()) throw std::runtime_error(tmp.string() + ": cannot write");
  });
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Checkpoints: RUN/checkpoints/iter-00001000.pt with the iteration, the parameters and Adam's state.
fs::path checkpoint_path(const fs::path& run, int64_t iteration) {
  char name[32];
  std::snprintf(name, sizeof name, "iter-%08lld.pt", static_cast<long long>(iteration));
  return run / "checkpoints" / name;
}

std::vector<fs::path> checkpoints(const fs::path& run) {
  std::vector<fs::path> found;
  if (!fs::is_directory(run / "checkpoints")) return found;
  for (const auto& e : fs::directory_iterator(run / "checkpoints")) {
    const std::string name = e.path().filename().string();
    if (name.rfind("iter-", 0) == 0 && e.path().extension() == ".pt") found.push_back(e.path());
  }
  std::sort(found.begin(), found.end());
  return found;
}

// The training state: the iteration, the parameters, Adam's state and the number of processes that trained.
torch::serialize::OutputArchive state_archive(int64_t iteration, int world_size, StepModel& model,
                                              torch::optim::Adam& optimizer) {
  torch::serialize::OutputArchive archive, params, state;
  archive.write("iteration", c10::IValue(iteration));
  archive.write("world_size", c10::IValue(int64_t(world_size)));
  model.save(params);
  optimizer.save(state);
  archive.write("model", params);
  archive.write("optimizer", state);
  return archive;
}

void save_checkpoint(const fs::path& run, int64_t iteration, int world_size, StepModel& model,
                     torch::optim::Adam& optimizer, int64_t keep) {
  output::write_file(checkpoint_path(run, iteration), [&](const fs::path& tmp) {
    state_archive(iteration, world_size, model, optimizer).save_to(tmp.string());
  });
  auto all = checkpoints(run);
  for (std::size_t k = 0; k + std::size_t(keep) < all.size(); ++k) fs::remove(all[k]);
}

std::runtime_error unusable(const std::string& what, const c10::Error& e) {
  return std::runtime_error(what + ": not a usable checkpoint (" + error_line(e) + ")");
}

// Restores the state (`what` names its source in errors); checkpoints from before world_size count as 1.
int64_t load_state(torch::serialize::InputArchive& archive, const std::string& what, int world_size,
                   StepModel& model, torch::optim::Adam& optimizer) {
  torch::serialize::InputArchive params, state;
  c10::IValue iteration, written_by(int64_t(1));
  try {
    archive.read("iteration", iteration);
    archive.try_read("world_size", written_by);
  } catch (const c10::Error& e) {
    throw unusable(what, e);
  }
  if (written_by.toInt() != world_size)
    throw std::runtime_error(what + ": --resume: the run was trained by " + std::to_string(written_by.toInt()) +
                             " process(es) (WORLD_SIZE) and is resumed by " + std::to_string(world_size) +
                             ": resume with the same world size");
  try {
    archive.read("model", params);
    archive.read("optimizer", state);
    model.load(params);
    optimizer.load(state);
  } catch (const c10::Error& e) {
    throw unusable(what, e);
  }
  return iteration.toInt();
}

int64_t load_checkpoint(const fs::path& path, int world_size, StepModel& model, torch::optim::Adam& optimizer) {
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path.string(), device_of(model));
  } catch (const c10::Error& e) {
    throw unusable(path.string(), e);
  }
  return load_state(archive, path.string(), world_size, model, optimizer);
}

// The config text without train.iterations and data.cache_mb: a resumed run may be given more iterations and
// another memory budget (which changes no result), nothing else new.
std::string without_iterations(const std::string& text) {
  YAML::Node root = YAML::Load(text);
  if (root["train"] && root["train"]["iterations"]) root["train"].remove("iterations");
  if (root["data"] && root["data"]["cache_mb"]) root["data"].remove("cache_mb");
  YAML::Emitter out;
  out << root;
  return out.c_str();
}

// Distances between rollout and ground truth over the first validation_steps frames of the validation
// trajectories rank, rank + world, ...: {sum, count} (the mean distance is their ratio over all ranks).
std::vector<double> validate(StepModel& model, const scene::SceneSource& source, const config::TrainConfig& c,
                             int rank, int world) {
  at::NoGradGuard no_grad;
  const int h = model.input_frames();
  const c10::Device device = device_of(model);
  const auto& trajectories = source.trajectories();
  double sum = 0;
  int64_t count = 0;
  for (std::size_t k = std::size_t(rank); k < trajectories.size() && int64_t(k) < c.validation_trajectories;
       k += std::size_t(world)) {
    const int64_t t0 = std::max<int64_t>(trajectories[k].first_frame, h - 1);
    const int64_t steps = std::min(c.validation_steps, trajectories[k].frames - 1 - t0);
    if (steps <= 0) continue;
    const scene::Clip clip = source.clip(k, t0 - h + 1, t0 + steps + 1);
    const scene::Scene& s = *clip.scene;
    const int64_t t = t0 - clip.offset;
    SceneState st = on_device(s.state(t, h), device);
    for (int64_t n = 0; n < steps; ++n) {
      st = scene::advance(st, model.step(st));
      sum += (st.positions - s.positions[t + n + 1].to(device)).norm(2, {1}).mean().item<double>();
      ++count;
    }
  }
  return {sum, double(count)};
}

// Where data sets in formats without random access are kept as HDF5 copies (data::hdf5_copy): DMCF_CACHE,
// else $XDG_CACHE_HOME/dmcf, else ~/.cache/dmcf; in its hdf5/ folder.
std::string hdf5_cache_root() {
  fs::path root;
  if (const char* v = std::getenv("DMCF_CACHE"); v && *v) root = v;
  else if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) root = fs::path(x) / "dmcf";
  else if (const char* h = std::getenv("HOME"); h && *h) root = fs::path(h) / ".cache" / "dmcf";
  else root = fs::temp_directory_path() / "dmcf-cache";
  return (root / "hdf5").string();
}

bool finite_gradients(StepModel& model) {
  for (const auto& p : model.parameters())
    if (p.grad().defined() && !at::isfinite(p.grad()).all().item<bool>()) return false;
  return true;
}

}  // namespace

at::Tensor position_loss(const at::Tensor& predicted, const at::Tensor& truth, const at::Tensor& fluid_neighbors,
                         const config::TrainConfig& c) {
  const at::Tensor weight = at::exp(-c.loss_neighbor_scale * fluid_neighbors.to(predicted.scalar_type()));
  const at::Tensor d2 = (truth - predicted).square().sum(1);
  return c.loss_fac * (weight * at::pow(d2 + 1e-9, c.loss_gamma)).mean();
}

double max_density(const at::Tensor& fluid, const at::Tensor& boundary, double r0) {
  const at::Tensor queries = pad_to3(fluid);  // the search works in 3D
  const at::Tensor points = boundary.size(0) ? at::cat({queries, pad_to3(boundary)}, 0) : queries;
  const NeighborList nl = find_neighbors(points, queries, r0, Window::Poly6, false);
  const at::Tensor rows = at::repeat_interleave(nl.row_splits.slice(0, 1) - nl.row_splits.slice(0, 0, -1));
  const at::Tensor rho = at::zeros({fluid.size(0)}, nl.importance.options()).index_add_(0, rows, nl.importance);
  return rho.numel() ? rho.max().item<double>() : 0.0;
}

int64_t pre_rollout(int64_t w, double threshold, const std::function<double()>& step) {
  double previous = 0;
  for (int64_t k = 0; k < w; ++k) {
    const double e = step();
    if (e > threshold && e > previous) return k + 1;
    previous = e;
  }
  return w;
}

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

WindowLoss window_loss(StepModel& model, const Sample& sample, const std::vector<double>& weights,
                       const InputNoise& noise, const config::TrainConfig& c, const at::Tensor& rotation) {
  const scene::Scene& s = *sample.scene;
  const c10::Device device = device_of(model);
  SceneState st = rotated(s.state(sample.start, model.input_frames()), rotation);
  add_noise(st, noise);
  st = on_device(st, device);
  // Ground-truth frame t, turned as the sample, on the model's device.
  const auto truth = [&](int64_t t) { return rotate(s.positions[t], rotation).to(device); };
  int64_t t = sample.start;
  WindowLoss out;
  {
    at::NoGradGuard no_grad;
    out.pre_steps = pre_rollout(sample.pre_steps, c.max_density_error, [&] {
      st = scene::advance(st, model.step(st));
      ++t;
      const double rho_gt = max_density(truth(t), st.boundary, model.radius());
      return std::abs(1 - max_density(st.positions, st.boundary, model.radius()) / rho_gt);
    });
  }
  for (int64_t n = 0; n < sample.window; ++n) {
    const StepResult r = model.step(st);
    const at::Tensor l =
        weights[std::size_t(n)] * position_loss(r.positions, truth(t + n + 1), r.fluid_neighbors, c);
    out.loss = out.loss.defined() ? out.loss + l : l;
    st = scene::advance(st, r);
  }
  return out;
}

// GNS normalises with its data set's statistics (metadata.json): a gns config that leaves vel_mean, vel_std,
// acc_mean or acc_std out takes them from the data set's metadata (GNS files carry them; our writers compute
// them), through the effective config, so that RUN/config.yaml and the model file keep them.
config::Config with_dataset_statistics(const config::Config& given, const data::Metadata& md) {
  if (given.model.name != "gns") return given;
  const GnsOptions& o = given.model.gns;
  const std::pair<const char*, std::pair<const std::vector<double>*, const std::vector<double>*>> keys[] = {
      {"vel_mean", {&o.vel_mean, &md.vel_mean}}, {"vel_std", {&o.vel_std, &md.vel_std}},
      {"acc_mean", {&o.acc_mean, &md.acc_mean}}, {"acc_std", {&o.acc_std, &md.acc_std}}};
  std::vector<std::string> overrides;
  for (const auto& [key, values] : keys) {
    const auto& [mine, data] = values;
    if (!mine->empty() || data->size() != std::size_t(o.dim)) continue;
    std::ostringstream v;
    v.precision(17);
    v << "model." << key << "=[";
    for (std::size_t i = 0; i < data->size(); ++i) v << (i ? ", " : "") << (*data)[i];
    overrides.push_back(v.str() + "]");
  }
  return overrides.empty() ? given : config::parse_config(given.text, given.file, overrides);
}

int train(const config::Config& given, const RunOptions& run) {
  if (given.data.path.empty())
    throw std::runtime_error(given.file + ": no data set: set data.path in the config or pass --data");
  const data::DataSet ds = data::open_dataset(given.data.path);
  const config::Config config = with_dataset_statistics(given, ds.metadata);
  const config::TrainConfig& c = config.train;
  const fs::path out = run.out;
  const int world = run.dist.world_size;
  const c10::DeviceGuard device_guard(run.device);  // the current device for what LibTorch allocates without one
  if (world > 1 && c.batch_size < world)
    throw std::runtime_error(config.file + ": train.batch_size (" + std::to_string(c.batch_size) +
                             ") is smaller than WORLD_SIZE (" + std::to_string(world) +
                             "): every process computes samples of each batch");
  const std::unique_ptr<ProcessGroup> dist = world > 1 ? std::make_unique<ProcessGroup>(run.dist, run.device) : nullptr;
  const int rank = dist ? dist->rank() : 0;
  const bool lead = rank == 0;  // the only rank that writes into the run directory and logs
  // Runs `work` on rank 0 and hands its result (or its error, which they then throw) to the other ranks, which
  // wait for it and return it; one process just runs it.
  const auto lead_first = [&](const std::string& key, const std::function<std::string()>& work) {
    if (!lead) return dist->receive(key);
    if (!dist) return work();
    std::string result;
    try {
      result = work();
    } catch (const std::exception& e) {
      dist->publish(key, false, e.what());
      throw;
    }
    dist->publish(key, true, result);
    return result;
  };
  torch::manual_seed(static_cast<uint64_t>(c.seed));
  const ModelPtr model = build_model(config);
  model->to(run.device);
  const scene::SceneOptions scene_options{config.data.gravity, model->dim()};
  // Frames on demand need random access: data in other formats is converted to HDF5 once (by rank 0 first, so
  // that the other ranks on its machine find the copy made).
  const std::shared_ptr<scene::FrameCache> cache = frame_cache(config.data, run.dist.local_world_size);
  data::DataSet frames_ds = ds;
  if (cache && ds.format != data::Format::hdf5) {
    const std::string root = hdf5_cache_root();
    const auto copy = [&] {
      if (lead)
        std::fprintf(stderr, "dmcf train: %s is %s data: reading its frames on demand from an HDF5 copy in %s\n",
                     ds.path.c_str(), data::format_name(ds.format), root.c_str());
      data::Progress bar(run.progress && lead);
      frames_ds = data::hdf5_copy(ds, root, [&](const std::string& split, uint64_t done, uint64_t total) {
        bar.update("to HDF5: " + split, done, total);
      });
      bar.finish();
    };
    lead_first("data", [&] {
      copy();
      return std::string();
    });
    if (!lead) copy();
  }
  const auto source = scene::open_source(frames_ds, config.data.train_split, scene_options,
                                         config.data.train_fraction, cache);
  std::unique_ptr<scene::SceneSource> valid;
  const bool has_valid = std::any_of(ds.splits.begin(), ds.splits.end(),
                                     [&](const auto& s) { return s.name == config.data.valid_split; });
  if (c.validate_every > 0 && has_valid)
    valid = scene::open_source(frames_ds, config.data.valid_split, scene_options, 1.0, cache);

  for (const auto& s : source->trajectories()) scene::check_compatible(*model, s, config.file);
  if (c.rotation_augmentation && model->dim() != 3)
    throw std::runtime_error(config.file + ": train.rotation_augmentation rotates about the y axis: it needs 3D data");
  torch::optim::Adam optimizer(model->parameters(), torch::optim::AdamOptions(c.lr.at(0)).eps(c.adam_eps));

  // The run directory (rank 0): config.yaml (the effective config), metrics.csv, checkpoints/, model.
  int64_t start = 0;
  const std::string header = "iteration,loss,lr,window,wmax,pre_steps,seconds,valid_mean_distance\n";
  std::ofstream csv;
  const auto open_run = [&] {
    const auto existing = checkpoints(out);
    if (run.resume) {
      if (existing.empty()) throw std::runtime_error(out.string() + ": --resume: no checkpoints to resume from");
      if (without_iterations(read_text(out / "config.yaml")) != without_iterations(config.text))
        throw std::runtime_error(out.string() + "/config.yaml: --resume: the run was started with another config "
                                 "(only train.iterations and data.cache_mb may change)");
      start = load_checkpoint(existing.back(), world, *model, optimizer);
    } else if (!existing.empty()) {
      throw std::runtime_error(out.string() + ": holds checkpoints of an earlier run: pass --resume, or another --out");
    }
    fs::create_directories(out / "checkpoints");
    write_text(out / "config.yaml", config.text);

    // metrics.csv: rows up to the resumed iteration are kept, so the file reads as one uninterrupted run.
    std::string kept = header;
    if (run.resume) {
      std::istringstream old(read_text(out / "metrics.csv"));
      std::string line;
      std::getline(old, line);
      while (std::getline(old, line))
        if (!line.empty() && std::stoll(line) <= start) kept += line + "\n";
    }
    write_text(out / "metrics.csv", kept);
    csv.open(out / "metrics.csv", std::ios::app);
  };
  // Rank 0 hands every rank its start state (fresh or resumed): the others need no access to the run directory.
  const std::string start_state = lead_first("start", [&] {
    open_run();
    std::ostringstream bytes;
    if (dist) state_archive(start, world, *model, optimizer).save_to(bytes);
    return bytes.str();
  });
  if (!lead) {
    torch::serialize::InputArchive archive;
    archive.load_from(start_state.data(), start_state.size(), run.device);
    start = load_state(archive, "rank 0's start state", world, *model, optimizer);
  }

  // SIGINT/SIGTERM are checked after each iteration (a checkpoint is then written).
  const output::DeferInterrupts signals;
  data::Progress bar(run.progress && lead, data::Progress::Unit::items, "it");
  const auto t_begin = std::chrono::steady_clock::now();
  const auto log = [&](const std::string& line) {
    if (!lead) return;
    bar.finish();
    std::fprintf(stderr, "%s\n", line.c_str());
  };
  char buf[256];
  BatchLoader loader(c, *source, *model, rank, world);
  for (int64_t it = start; it < c.iterations; ++it) {
    const auto t0 = std::chrono::steady_clock::now();
    const double lr = c.lr.at(it);
    for (auto& group : optimizer.param_groups()) static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
    const std::vector<double> weights = c.step_weights(it);
    const auto wmax = static_cast<int64_t>(c.wmax.at(it));
    // Every rank draws the whole global batch (so the random stream is the same) and computes its own share.
    const std::vector<BatchLoader::Item> batch = loader.take(it, c.iterations);

    optimizer.zero_grad();
    double loss = 0, pre_steps = 0;
    for (const BatchLoader::Item& b : batch) {
      const WindowLoss wl = window_loss(*model, b.item.sample, weights, b.item.noise, c, b.item.rotation);
      (wl.loss / double(c.batch_size)).backward();
      loss += wl.loss.item<double>() / double(c.batch_size);
      pre_steps += double(wl.pre_steps) / double(c.batch_size);
    }
    // A signal on any rank stops every rank after this iteration (one collective decides, so all agree).
    int stop = 0;
    if (dist) {
      const int sig = output::DeferInterrupts::signal();
      std::vector<double> stats{loss, pre_steps, double(sig == SIGINT), double(sig == SIGTERM)};
      dist->sum(stats);
      loss = stats[0];
      pre_steps = stats[1];
      stop = stats[3] > 0 ? SIGTERM : stats[2] > 0 ? SIGINT : 0;
      dist->sum_gradients(model->parameters());
    }
    // On summed values, so with several ranks all of them see the same verdict and stop together.
    if (!std::isfinite(loss) || !finite_gradients(*model)) {
      if (lead) {
        const auto kept_ckpt = checkpoints(out);
        log("dmcf train: iteration " + std::to_string(it + 1) + ": the " +
            (std::isfinite(loss) ? std::string("gradient") : "loss (" + std::to_string(loss) + ")") +
            " is not finite; stopped. Last good checkpoint: " +
            (kept_ckpt.empty() ? std::string("none") : kept_ckpt.back().string()));
      }
      return 1;
    }
    optimizer.step();
    const int64_t done = it + 1;
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    double valid_distance = NAN;
    if (valid && (done % c.validate_every == 0 || done == c.iterations)) {
      std::vector<double> v = validate(*model, *valid, c, rank, world);
      if (dist) dist->sum(v);
      if (v[1] > 0) valid_distance = v[0] / v[1];
    }
    if (!dist) stop = output::DeferInterrupts::signal();
    if (!lead) {
      if (stop) return 128 + stop;
      continue;
    }
    std::snprintf(buf, sizeof buf, "%lld,%.9g,%.6g,%zu,%lld,%.2f,%.4f,", static_cast<long long>(done), loss, lr,
                  weights.size(), static_cast<long long>(wmax), pre_steps, seconds);
    csv << buf;
    if (!std::isnan(valid_distance)) csv << valid_distance;
    csv << "\n" << std::flush;

    const bool checkpoint = done % c.checkpoint_every == 0 || done == c.iterations || stop;
    if (checkpoint) save_checkpoint(out, done, world, *model, optimizer, c.keep_checkpoints);
    std::snprintf(buf, sizeof buf, "loss %.3e lr %.1e win %zu wmax %lld", loss, lr, weights.size(),
                  static_cast<long long>(wmax));
    if (!std::isnan(valid_distance) || (!run.progress && checkpoint)) {
      const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_begin).count();
      std::string line = "dmcf train: iteration " + std::to_string(done) + "/" + std::to_string(c.iterations) + " " +
                         buf + " (" + std::to_string(double(done - start) / total).substr(0, 5) + " it/s)";
      if (!std::isnan(valid_distance)) line += " valid mean distance " + std::to_string(valid_distance);
      log(line);
    }
    bar.update("train", uint64_t(done), uint64_t(c.iterations), buf);
    if (stop) {
      log("dmcf train: interrupted; wrote " + checkpoint_path(out, done).string() + " (continue with --resume)");
      return 128 + stop;
    }
  }
  if (!lead) return 0;
  if (cache) {
    const scene::FrameCache::Stats st = cache->stats();
    std::snprintf(buf, sizeof buf, "dmcf train: frame cache: %.1f MB held of %.1f MB; %llu of %llu frames found there",
                  double(st.bytes) / (1 << 20), double(cache->budget()) / (1 << 20),
                  static_cast<unsigned long long>(st.hits), static_cast<unsigned long long>(st.hits + st.misses));
    log(buf);
  }
  bar.finish();
  save_model((out / "model").string(), config, *model);
  std::printf("trained %lld iterations; wrote %s\n", static_cast<long long>(c.iterations), (out / "model").c_str());
  return 0;
}

}  // namespace dmcf::train
