// The run directory of `dmcf train`: RUN/config.yaml, RUN/metrics.csv, the checkpoints and the model file.
#include "train/run_dir.h"

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "model_file/model_file.h"
#include "output/output.h"
#include "output/text.h"
#include "runtime/error_line.h"

namespace fs = std::filesystem;

namespace dmcf::train {
namespace {

std::runtime_error unusable(const std::string& what, const c10::Error& e) {
  return std::runtime_error(what + ": not a usable checkpoint (" + error_line(e) + ")");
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

}  // namespace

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

int64_t open_run(const fs::path& out, bool resume, const config::Config& config, int world,
                 StepModel& model, torch::optim::Adam& optimizer, std::ofstream& csv) {
  int64_t start = 0;
  const std::string header = "iteration,loss,lr,window,wmax,pre_steps,seconds,valid_mean_distance\n";
  const auto existing = checkpoints(out);
  if (resume) {
    if (existing.empty()) throw std::runtime_error(out.string() + ": --resume: no checkpoints to resume from");
    if (without_iterations(output::read_text(out / "config.yaml")) != without_iterations(config.text))
      throw std::runtime_error(out.string() + "/config.yaml: --resume: the run was started with another config "
                               "(only train.iterations and data.cache_mb may change)");
    start = load_checkpoint(existing.back(), world, model, optimizer);
  } else if (!existing.empty()) {
    throw std::runtime_error(out.string() + ": holds checkpoints of an earlier run: pass --resume, or another --out");
  }
  fs::create_directories(out / "checkpoints");
  output::write_text(out / "config.yaml", config.text);

  // metrics.csv: rows up to the resumed iteration are kept, so the file reads as one uninterrupted run.
  std::string kept = header;
  if (resume && fs::exists(out / "metrics.csv")) {
    std::istringstream old(output::read_text(out / "metrics.csv"));
    std::string line;
    std::getline(old, line);
    while (std::getline(old, line))
      if (!line.empty() && std::stoll(line) <= start) kept += line + "\n";
  }
  output::write_text(out / "metrics.csv", kept);
  csv.open(out / "metrics.csv", std::ios::app);
  return start;
}

fs::path write_model_file(const fs::path& out, const config::Config& config, StepModel& model) {
  save_model((out / "model").string(), config, model);
  return out / "model";
}

}  // namespace dmcf::train
