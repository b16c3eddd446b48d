// `dmcf train`'s loop: the process group, the model, its data and run directory, then the iterations (the
// gradient of the batch, the Adam step, validation, metrics.csv, checkpoints and the log).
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
#include <sstream>
#include <stdexcept>

#include "data/dataset.h"
#include "output/progress.h"
#include "model_file/model_file.h"
#include "output/output.h"
#include "train/run_dir.h"

namespace fs = std::filesystem;

namespace dmcf::train {
namespace {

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

// Rank 0's output while training: the progress bar and the log lines on stderr (the bar is cleared first).
struct Log {
  Log(bool lead, bool progress) : lead(lead), bar(progress && lead, output::Progress::Unit::items, "it") {}
  void operator()(const std::string& line) {
    if (!lead) return;
    bar.finish();
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  const bool lead;
  output::Progress bar;
};

// One iteration's line of metrics.csv.
struct Row {
  int64_t done = 0;
  double loss = 0, lr = 0;
  std::size_t window = 0;
  int64_t wmax = 0;
  double pre_steps = 0, seconds = 0, valid_distance = NAN;
};

// One rank's training run: its process group, the model and its optimizer, the data, the run directory (rank 0).
struct Trainer {
  Trainer(const config::Config& config, const data::DataSet& ds, const RunOptions& run);
  // Runs `work` on rank 0 and hands its result (or its error, which they then throw) to the other ranks, which
  // wait for it and return it; one process just runs it.
  std::string lead_first(const std::string& key, const std::function<std::string()>& work);
  // The training and validation sources; data in other formats than HDF5 through its HDF5 copy.
  void open_sources(const data::DataSet& ds);
  // The run directory opened by rank 0, whose start state (fresh or resumed) every rank then takes.
  void start_state();
  // The iterations from `start` on: train()'s exit code.
  int iterate();
  // The loss of this rank's share of the batch, its gradients (summed across ranks) and a signal to stop.
  struct Losses {
    double loss = 0, pre_steps = 0;
    int stop = 0;
  };
  Losses backward(const std::vector<BatchLoader::Item>& batch, const std::vector<double>& weights);
  // The mean validation distance after iteration `done` when it validates (else NaN).
  double validation(int64_t done);
  // Rank 0: the row of metrics.csv, the checkpoint, the log line and the progress bar of an iteration.
  void report(const Row& row, bool stop, std::chrono::steady_clock::time_point t_begin, Log& log);
  // Rank 0 after the last iteration: the frame cache's figures, the model file.
  int finish(Log& log);

  const config::Config& config;
  const config::TrainConfig& c;
  const RunOptions& run;
  const fs::path out;
  const int world;
  const c10::DeviceGuard device_guard;  // the current device for what LibTorch allocates without one
  const std::unique_ptr<ProcessGroup> dist;
  const int rank;
  const bool lead;  // the only rank that writes into the run directory and logs
  const ModelPtr model;
  torch::optim::Adam optimizer;
  std::shared_ptr<scene::FrameCache> cache;
  std::unique_ptr<scene::SceneSource> source, valid;
  int64_t start = 0;
  std::ofstream csv;
};

ModelPtr seeded_model(const config::Config& config, c10::Device device) {
  torch::manual_seed(static_cast<uint64_t>(config.train.seed));
  const ModelPtr model = build_model(config);
  model->to(device);
  return model;
}

Trainer::Trainer(const config::Config& config, const data::DataSet& ds, const RunOptions& run)
    : config(config),
      c(config.train),
      run(run),
      out(run.out),
      world(run.dist.world_size),
      device_guard(run.device),
      dist(world > 1 ? std::make_unique<ProcessGroup>(run.dist, run.device) : nullptr),
      rank(dist ? dist->rank() : 0),
      lead(rank == 0),
      model(seeded_model(config, run.device)),
      optimizer(model->parameters(), torch::optim::AdamOptions(c.lr.at(0)).eps(c.adam_eps)) {
  open_sources(ds);
  for (const auto& s : source->trajectories()) scene::check_compatible(*model, s, config.file);
  if (c.rotation_augmentation && model->dim() != 3)
    throw std::runtime_error(config.file + ": train.rotation_augmentation rotates about the y axis: it needs 3D data");
}

std::string Trainer::lead_first(const std::string& key, const std::function<std::string()>& work) {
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
}

void Trainer::open_sources(const data::DataSet& ds) {
  const scene::SceneOptions scene_options{config.data.gravity, model->dim()};
  // Frames on demand need random access: data in other formats is converted to HDF5 once (by rank 0 first, so
  // that the other ranks on its machine find the copy made).
  cache = frame_cache(config.data, run.dist.local_world_size);
  data::DataSet frames_ds = ds;
  if (cache && ds.format != data::Format::hdf5) {
    const std::string root = hdf5_cache_root();
    const auto copy = [&] {
      if (lead)
        std::fprintf(stderr, "dmcf train: %s is %s data: reading its frames on demand from an HDF5 copy in %s\n",
                     ds.path.c_str(), data::format_name(ds.format), root.c_str());
      output::Progress bar(run.progress && lead);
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
  source = scene::open_source(frames_ds, config.data.train_split, scene_options, config.data.train_fraction, cache);
  const bool has_valid = std::any_of(ds.splits.begin(), ds.splits.end(),
                                     [&](const auto& s) { return s.name == config.data.valid_split; });
  if (c.validate_every > 0 && has_valid)
    valid = scene::open_source(frames_ds, config.data.valid_split, scene_options, 1.0, cache);
}

void Trainer::start_state() {
  // The run directory (rank 0): config.yaml (the effective config), metrics.csv, checkpoints/, model.
  // Rank 0 hands every rank its start state (fresh or resumed): the others need no access to the run directory.
  const std::string start_state = lead_first("start", [&] {
    start = open_run(out, run.resume, config, world, *model, optimizer, csv);
    std::ostringstream bytes;
    if (dist) state_archive(start, world, *model, optimizer).save_to(bytes);
    return bytes.str();
  });
  if (!lead) {
    torch::serialize::InputArchive archive;
    archive.load_from(start_state.data(), start_state.size(), run.device);
    start = load_state(archive, "rank 0's start state", world, *model, optimizer);
  }
}

int Trainer::iterate() {
  // SIGINT/SIGTERM are checked after each iteration (a checkpoint is then written).
  const output::DeferInterrupts signals;
  Log log(lead, run.progress);
  const auto t_begin = std::chrono::steady_clock::now();
  BatchLoader loader(c, *source, *model, rank, world);
  for (int64_t it = start; it < c.iterations; ++it) {
    const auto t0 = std::chrono::steady_clock::now();
    const double lr = c.lr.at(it);
    for (auto& group : optimizer.param_groups()) static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
    const std::vector<double> weights = c.step_weights(it);
    const auto wmax = static_cast<int64_t>(c.wmax.at(it));
    // Every rank draws the whole global batch (so the random stream is the same) and computes its own share.
    const std::vector<BatchLoader::Item> batch = loader.take(it, c.iterations);

    const Losses l = backward(batch, weights);
    // On summed values, so with several ranks all of them see the same verdict and stop together.
    if (!std::isfinite(l.loss) || !finite_gradients(*model)) {
      if (lead) {
        const auto kept_ckpt = checkpoints(out);
        log("dmcf train: iteration " + std::to_string(it + 1) + ": the " +
            (std::isfinite(l.loss) ? std::string("gradient") : "loss (" + std::to_string(l.loss) + ")") +
            " is not finite; stopped. Last good checkpoint: " +
            (kept_ckpt.empty() ? std::string("none") : kept_ckpt.back().string()));
      }
      return 1;
    }
    optimizer.step();
    const int64_t done = it + 1;
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double valid_distance = validation(done);
    const int stop = dist ? l.stop : output::DeferInterrupts::signal();
    if (!lead) {
      if (stop) return 128 + stop;
      continue;
    }
    report({done, l.loss, lr, weights.size(), wmax, l.pre_steps, seconds, valid_distance}, stop, t_begin, log);
    if (stop) {
      log("dmcf train: interrupted; wrote " + checkpoint_path(out, done).string() + " (continue with --resume)");
      return 128 + stop;
    }
  }
  return lead ? finish(log) : 0;
}

Trainer::Losses Trainer::backward(const std::vector<BatchLoader::Item>& batch, const std::vector<double>& weights) {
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
  return {loss, pre_steps, stop};
}

double Trainer::validation(int64_t done) {
  double valid_distance = NAN;
  if (valid && (done % c.validate_every == 0 || done == c.iterations)) {
    std::vector<double> v = validate(*model, *valid, c, rank, world);
    if (dist) dist->sum(v);
    if (v[1] > 0) valid_distance = v[0] / v[1];
  }
  return valid_distance;
}

void Trainer::report(const Row& row, bool stop, std::chrono::steady_clock::time_point t_begin, Log& log) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%lld,%.9g,%.6g,%zu,%lld,%.2f,%.4f,", static_cast<long long>(row.done), row.loss,
                row.lr, row.window, static_cast<long long>(row.wmax), row.pre_steps, row.seconds);
  csv << buf;
  if (!std::isnan(row.valid_distance)) csv << row.valid_distance;
  csv << "\n" << std::flush;

  const bool checkpoint = row.done % c.checkpoint_every == 0 || row.done == c.iterations || stop;
  if (checkpoint) save_checkpoint(out, row.done, world, *model, optimizer, c.keep_checkpoints);
  std::snprintf(buf, sizeof buf, "loss %.3e lr %.1e win %zu wmax %lld", row.loss, row.lr, row.window,
                static_cast<long long>(row.wmax));
  if (!std::isnan(row.valid_distance) || (!run.progress && checkpoint)) {
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_begin).count();
    std::string line = "dmcf train: iteration " + std::to_string(row.done) + "/" + std::to_string(c.iterations) + " " +
                       buf + " (" + std::to_string(double(row.done - start) / total).substr(0, 5) + " it/s)";
    if (!std::isnan(row.valid_distance)) line += " valid mean distance " + std::to_string(row.valid_distance);
    log(line);
  }
  log.bar.update("train", uint64_t(row.done), uint64_t(c.iterations), buf);
}

int Trainer::finish(Log& log) {
  char buf[256];
  if (cache) {
    const scene::FrameCache::Stats st = cache->stats();
    std::snprintf(buf, sizeof buf, "dmcf train: frame cache: %.1f MB held of %.1f MB; %llu of %llu frames found there",
                  double(st.bytes) / (1 << 20), double(cache->budget()) / (1 << 20),
                  static_cast<unsigned long long>(st.hits), static_cast<unsigned long long>(st.hits + st.misses));
    log(buf);
  }
  log.bar.finish();
  const fs::path model_file = write_model_file(out, config, *model);
  std::printf("trained %lld iterations; wrote %s\n", static_cast<long long>(c.iterations), model_file.c_str());
  return 0;
}

}  // namespace

int train(const config::Config& given, const RunOptions& run) {
  if (given.data.path.empty())
    throw std::runtime_error(given.file + ": no data set: set data.path in the config or pass --data");
  const data::DataSet ds = data::open_dataset(given.data.path);
  const config::Config config = with_dataset_statistics(given, ds.metadata);
  const config::TrainConfig& c = config.train;
  const int world = run.dist.world_size;
  if (world > 1 && c.batch_size < world)
    throw std::runtime_error(config.file + ": train.batch_size (" + std::to_string(c.batch_size) +
                             ") is smaller than WORLD_SIZE (" + std::to_string(world) +
                             "): every process computes samples of each batch");
  Trainer trainer(config, ds, run);
  trainer.start_state();
  return trainer.iterate();
}

}  // namespace dmcf::train
