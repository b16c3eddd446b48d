#include "config/config.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "config/yaml_reader.h"

namespace dmcf::config {
namespace {

void read_data(const YamlReader& r, const YAML::Node& n, DataConfig& d) {
  r.keys(n, "data", {"path", "train_split", "valid_split", "train_fraction", "gravity", "cache_mb"});
  if (n["path"]) d.path = r.text(n["path"], "data.path");
  if (n["train_split"]) d.train_split = r.text(n["train_split"], "data.train_split");
  if (n["valid_split"]) d.valid_split = r.text(n["valid_split"], "data.valid_split");
  if (n["train_fraction"]) {
    d.train_fraction = r.positive(n["train_fraction"], "data.train_fraction");
    if (d.train_fraction > 1) r.expected(n["train_fraction"], "data.train_fraction", "a number in (0, 1]");
  }
  if (n["gravity"]) d.gravity = r.numbers(n["gravity"], "data.gravity");
  if (const YAML::Node c = n["cache_mb"]) {
    if (c.IsScalar() && c.Scalar() == "all") d.cache_mb = DataConfig::kCacheAll;
    else if (c.IsScalar() && !c.Scalar().empty() && c.Scalar().find_first_not_of("0123456789") == std::string::npos)
      d.cache_mb = r.integer(c, "data.cache_mb", 0);
    else r.expected(c, "data.cache_mb", "an integer >= 0 (MB) or all");
  }
}

// A schedule from the keys values_key and boundaries_key; either may be left out (the default's is kept).
Schedule read_schedule(const YamlReader& r, const YAML::Node& n, const std::string& values_key,
                       const std::string& boundaries_key, Schedule s, bool integral) {
  const YAML::Node values = n[values_key], boundaries = n[boundaries_key];
  if (values) {
    s.values = r.numbers(values, "train." + values_key);
    for (std::size_t k = 0; k < s.values.size(); ++k)
      if (integral && (s.values[k] < 0 || s.values[k] != std::floor(s.values[k])))
        r.expected(values[k], "train." + values_key + "[" + std::to_string(k) + "]", "an integer >= 0");
  }
  if (boundaries) s.boundaries = r.integers(boundaries, "train." + boundaries_key, 1);
  if (s.values.size() != s.boundaries.size() + 1)
    r.fail(values ? values : boundaries, "train." + values_key,
           "expected one value more than " + boundaries_key + " (" + std::to_string(s.boundaries.size()) +
               "), found " + std::to_string(s.values.size()));
  if (!std::is_sorted(s.boundaries.begin(), s.boundaries.end()))
    r.expected(boundaries, "train." + boundaries_key, "increasing iterations");
  return s;
}

// The learning rate: lr_values (with lr_boundaries), or lr multiplied by lr_factor at each boundary.
Schedule read_lr(const YamlReader& r, const YAML::Node& n, const Schedule& defaults) {
  if (n["lr_values"]) {
    for (const char* key : {"lr", "lr_factor"})
      if (n[key])
        r.fail(n[key], std::string("train.") + key, "give either lr_values or lr and lr_factor, not both");
    const Schedule s = read_schedule(r, n, "lr_values", "lr_boundaries", defaults, false);
    for (std::size_t k = 0; k < s.values.size(); ++k)
      if (s.values[k] <= 0) r.expected(n["lr_values"][k], "train.lr_values[" + std::to_string(k) + "]", "> 0");
    return s;
  }
  Schedule s = defaults;
  if (n["lr_boundaries"]) s.boundaries = r.integers(n["lr_boundaries"], "train.lr_boundaries", 1);
  if (!std::is_sorted(s.boundaries.begin(), s.boundaries.end()))
    r.expected(n["lr_boundaries"], "train.lr_boundaries", "increasing iterations");
  const double lr = n["lr"] ? r.positive(n["lr"], "train.lr") : defaults.values.front();
  const double factor = n["lr_factor"] ? r.positive(n["lr_factor"], "train.lr_factor") : 0.5;
  s.values.assign(1, lr);
  for (std::size_t k = 0; k < s.boundaries.size(); ++k) s.values.push_back(s.values.back() * factor);
  return s;
}

void read_train(const YamlReader& r, const YAML::Node& n, TrainConfig& t) {
  r.keys(n, "train",
         {"iterations", "batch_size", "seed", "lr", "lr_values", "lr_boundaries", "lr_factor", "adam_eps", "window",
          "window_boundaries", "time_blend", "wmax", "wmax_boundaries", "max_density_error", "noise", "noise_std",
          "rotation_augmentation", "loss_fac", "loss_gamma", "loss_neighbor_scale", "checkpoint_every",
          "keep_checkpoints", "validate_every", "validation_trajectories", "validation_steps"});
  if (n["iterations"]) t.iterations = r.integer(n["iterations"], "train.iterations", 0);
  if (n["batch_size"]) t.batch_size = r.integer(n["batch_size"], "train.batch_size", 1);
  if (n["seed"]) t.seed = r.integer(n["seed"], "train.seed", 0);
  t.lr = read_lr(r, n, t.lr);
  if (n["adam_eps"]) t.adam_eps = r.positive(n["adam_eps"], "train.adam_eps");
  t.window = read_schedule(r, n, "window", "window_boundaries", t.window, true);
  for (std::size_t k = 0; k < t.window.values.size(); ++k)
    if (t.window.values[k] < 1) r.expected(n["window"], "train.window", "window lengths >= 1");
  if (n["time_blend"]) t.time_blend = r.integer(n["time_blend"], "train.time_blend", 1);
  t.wmax = read_schedule(r, n, "wmax", "wmax_boundaries", t.wmax, true);
  if (n["max_density_error"]) t.max_density_error = r.positive(n["max_density_error"], "train.max_density_error");
  if (n["noise"]) {
    const std::string v = r.text(n["noise"], "train.noise");
    if (v != "jitter" && v != "random_walk") r.expected(n["noise"], "train.noise", "jitter or random_walk");
    t.noise = v == "jitter" ? TrainConfig::Noise::Jitter : TrainConfig::Noise::RandomWalk;
  }
  if (n["noise_std"]) t.noise_std = r.non_negative(n["noise_std"], "train.noise_std");
  if (n["rotation_augmentation"])
    t.rotation_augmentation = r.boolean(n["rotation_augmentation"], "train.rotation_augmentation");
  if (n["loss_fac"]) t.loss_fac = r.positive(n["loss_fac"], "train.loss_fac");
  if (n["loss_gamma"]) t.loss_gamma = r.positive(n["loss_gamma"], "train.loss_gamma");
  if (n["loss_neighbor_scale"])
    t.loss_neighbor_scale = r.non_negative(n["loss_neighbor_scale"], "train.loss_neighbor_scale");
  if (n["checkpoint_every"]) t.checkpoint_every = r.integer(n["checkpoint_every"], "train.checkpoint_every", 1);
  if (n["keep_checkpoints"]) t.keep_checkpoints = r.integer(n["keep_checkpoints"], "train.keep_checkpoints", 1);
  if (n["validate_every"]) t.validate_every = r.integer(n["validate_every"], "train.validate_every", 0);
  if (n["validation_trajectories"])
    t.validation_trajectories = r.integer(n["validation_trajectories"], "train.validation_trajectories", 1);
  if (n["validation_steps"]) t.validation_steps = r.integer(n["validation_steps"], "train.validation_steps", 1);
}

// Applies "a.b=value" to the tree; the value is YAML ("[1, 2]", "true", "0.5").
void apply_override(YAML::Node& root, const std::string& assignment, const std::string& file) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw std::runtime_error("--set '" + assignment + "': expected key.path=value");
  const std::string path = assignment.substr(0, eq);
  YAML::Node value = parse_yaml(assignment.substr(eq + 1), "--set " + path);
  std::vector<std::string> keys;
  for (std::size_t start = 0;;) {
    const auto dot = path.find('.', start);
    keys.push_back(path.substr(start, dot - start));
    if (keys.back().empty()) throw std::runtime_error("--set '" + assignment + "': empty key in '" + path + "'");
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  // Walk by reassignment: YAML::Node's operator[] returns handles into the same tree.
  std::vector<YAML::Node> chain = {root};
  for (std::size_t k = 0; k + 1 < keys.size(); ++k) {
    YAML::Node next = chain.back()[keys[k]];
    if (next.IsDefined() && !next.IsMap())
      throw std::runtime_error(file + ": --set " + path + ": '" + keys[k] + "' is not a section");
    if (!next.IsDefined()) chain.back()[keys[k]] = YAML::Node(YAML::NodeType::Map);
    chain.push_back(chain.back()[keys[k]]);
  }
  chain.back()[keys.back()] = value;
}

}  // namespace

double Schedule::at(int64_t iteration) const {
  const auto passed = std::upper_bound(boundaries.begin(), boundaries.end(), iteration) - boundaries.begin();
  return values[static_cast<std::size_t>(passed)];
}

std::vector<double> TrainConfig::step_weights(int64_t iteration) const {
  const auto length = static_cast<std::size_t>(window.at(iteration));
  std::vector<double> w(length, 1.0);
  const auto passed = std::upper_bound(window.boundaries.begin(), window.boundaries.end(), iteration) -
                      window.boundaries.begin();
  if (passed == 0) return w;
  const auto previous = static_cast<std::size_t>(window.values[static_cast<std::size_t>(passed - 1)]);
  if (previous >= length) return w;
  const double diff = static_cast<double>(length - previous);
  const double a = static_cast<double>(iteration - window.boundaries[static_cast<std::size_t>(passed - 1)] + 1) /
                   static_cast<double>(time_blend);
  for (std::size_t k = 0; k < length - previous; ++k)
    w[previous + k] = std::clamp(a - static_cast<double>(k) / diff, 0.0, 1.0);
  return w;
}

Config load_config(const std::string& path, const std::vector<std::string>& overrides) {
  return parse_config(read_config_file(path), path, overrides);
}

Config parse_config(const std::string& text, const std::string& path, const std::vector<std::string>& overrides) {
  YAML::Node root = parse_yaml(text, path);
  Config c;
  c.file = path;
  c.text = text;
  std::string where = path;
  if (!overrides.empty()) {
    if (!root.IsMap()) YamlReader(path).expected(root, "(top level)", "a map");
    for (const auto& o : overrides) apply_override(root, o, path);
    YAML::Emitter out;
    out << root;
    c.text = std::string(out.c_str()) + "\n";
    where = path + " (with --set)";
  }
  const YamlReader r(where);
  r.keys(root, "", {"data", "model", "train"});
  if (!root["model"]) r.fail(root, "model", "missing: a config needs a model section");
  if (root["data"]) read_data(r, root["data"], c.data);
  read_model(r, root["model"], c.model);
  if (root["train"]) read_train(r, root["train"], c.train);
  return c;
}

}  // namespace dmcf::config
