// The GNS normalisation statistics of `dmcf train`: values a gns config leaves out come from the data set.
#include "train/trainer.h"

#include <sstream>

#include <yaml-cpp/yaml.h>

namespace dmcf::train {
namespace {

// [v0, v1, ...] as a flow sequence of 17-digit numbers (which read back as the same doubles).
YAML::Node flow_sequence(const std::vector<double>& values) {
  YAML::Node seq(YAML::NodeType::Sequence);
  seq.SetStyle(YAML::EmitterStyle::Flow);
  for (double x : values) {
    std::ostringstream v;
    v.precision(17);
    v << x;
    seq.push_back(v.str());
  }
  return seq;
}

}  // namespace

// GNS normalises with its data set's statistics (metadata.json): a gns config that leaves vel_mean, vel_std,
// acc_mean or acc_std out takes them from the data set's metadata (GNS files carry them; our writers compute
// them), set in the parsed config and in its effective text, so that RUN/config.yaml and the model file keep
// them.
config::Config with_dataset_statistics(const config::Config& given, const data::Metadata& md) {
  if (given.model.name != "gns") return given;
  config::Config config = given;
  GnsOptions& o = config.model.gns;
  const std::pair<const char*, std::pair<std::vector<double>*, const std::vector<double>*>> keys[] = {
      {"vel_mean", {&o.vel_mean, &md.vel_mean}}, {"vel_std", {&o.vel_std, &md.vel_std}},
      {"acc_mean", {&o.acc_mean, &md.acc_mean}}, {"acc_std", {&o.acc_std, &md.acc_std}}};
  YAML::Node root = YAML::Load(given.text);
  bool changed = false;
  for (const auto& [key, values] : keys) {
    const auto& [mine, data] = values;
    if (!mine->empty() || data->size() != std::size_t(o.dim)) continue;
    *mine = *data;
    root["model"][key] = flow_sequence(*data);
    changed = true;
  }
  if (!changed) return given;
  // The effective text as a --set of the same values writes it.
  YAML::Emitter out;
  out << root;
  config.text = std::string(out.c_str()) + "\n";
  return config;
}

}  // namespace dmcf::train
