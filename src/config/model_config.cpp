#include "config/model_config.h"

namespace dmcf::config {
namespace {

void read_dmcf(const YamlReader& r, const YAML::Node& n, DmcfOptions& o) {
  if (n["dim"]) {
    o.dim = static_cast<int>(r.integer(n["dim"], "model.dim", 2));
    if (o.dim > 3) r.expected(n["dim"], "model.dim", "2 or 3");
  }
  if (n["layer_channels"]) {
    const YAML::Node lc = n["layer_channels"];
    if (!lc.IsSequence()) r.expected(lc, "model.layer_channels", "a list of lists of channel counts");
    o.layer_channels.clear();
    for (std::size_t l = 0; l < lc.size(); ++l)
      o.layer_channels.push_back(r.integers(lc[l], "model.layer_channels[" + std::to_string(l) + "]", 1));
  }
  if (n["out_channels"]) o.out_channels = r.integer(n["out_channels"], "model.out_channels", 1);
  if (n["conv_kernel"]) o.conv_kernel = r.integers(n["conv_kernel"], "model.conv_kernel", 1);
  if (n["ascc_kernel"]) o.ascc_kernel = r.integers(n["ascc_kernel"], "model.ascc_kernel", 1);
  if (n["strides"]) o.strides = r.integers(n["strides"], "model.strides", 1);
  if (n["particle_radii"]) o.particle_radii = r.numbers(n["particle_radii"], "model.particle_radii");
  if (n["voxel_size"]) o.voxel_size = r.numbers(n["voxel_size"], "model.voxel_size");
  if (n["dt"]) o.dt = r.positive(n["dt"], "model.dt");
  if (n["out_scale"]) o.out_scale = r.numbers(n["out_scale"], "model.out_scale");
  if (n["use_acc"]) o.use_acc = r.boolean(n["use_acc"], "model.use_acc");
  if (n["gravity_transform"]) o.gravity_transform = r.boolean(n["gravity_transform"], "model.gravity_transform");
}

}  // namespace

void read_model(const YamlReader& r, const YAML::Node& m, ModelConfig& c) {
  r.keys(m, "model",
         {"name", "dim", "layer_channels", "out_channels", "conv_kernel", "ascc_kernel", "strides", "particle_radii",
          "voxel_size", "dt", "out_scale", "use_acc", "gravity_transform"});
  if (m["name"]) c.name = r.text(m["name"], "model.name");
  if (c.name != "dmcf")
    r.expected(m["name"], "model.name", "dmcf (the cconv, pointnet and gns baselines are not built yet)");
  read_dmcf(r, m, c.dmcf);
}

}  // namespace dmcf::config
