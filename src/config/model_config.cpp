#include "config/model_config.h"

namespace dmcf::config {
namespace {

int read_dim(const YamlReader& r, const YAML::Node& n, int dim) {
  if (!n["dim"]) return dim;
  const long d = r.integer(n["dim"], "model.dim", 2);
  if (d > 3) r.expected(n["dim"], "model.dim", "2 or 3");
  return static_cast<int>(d);
}

// A list of `dim` numbers, one per axis.
std::vector<double> per_axis(const YamlReader& r, const YAML::Node& n, const std::string& path, int dim,
                             bool positive) {
  std::vector<double> v = r.numbers(n, path);
  if (v.size() != static_cast<std::size_t>(dim))
    r.expected(n, path, std::to_string(dim) + " numbers (one per axis of model.dim)");
  for (std::size_t k = 0; k < v.size(); ++k)
    if (positive && !(v[k] > 0)) r.expected(n[k], path + "[" + std::to_string(k) + "]", "a number > 0");
  return v;
}

void read_dmcf(const YamlReader& r, const YAML::Node& n, DmcfOptions& o) {
  r.keys(n, "model",
         {"name", "dim", "layer_channels", "out_channels", "conv_kernel", "ascc_kernel", "strides", "particle_radii",
          "voxel_size", "dt", "out_scale", "use_acc", "gravity_transform", "output", "query_points",
          "boundary_all_layers"});
  o.dim = read_dim(r, n, o.dim);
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
  // The ablation switches (dmcf_options.h).
  if (n["output"]) {
    const std::string v = r.text(n["output"], "model.output");
    if (v != "ascc" && v != "cconv") r.expected(n["output"], "model.output", "ascc or cconv");
    o.output = v == "ascc" ? DmcfOptions::Output::Ascc : DmcfOptions::Output::Cconv;
  }
  if (n["query_points"]) {
    const std::string v = r.text(n["query_points"], "model.query_points");
    if (v != "voxel" && v != "particles") r.expected(n["query_points"], "model.query_points", "voxel or particles");
    o.query_points = v == "voxel" ? DmcfOptions::QueryPoints::Voxel : DmcfOptions::QueryPoints::Particles;
  }
  if (n["boundary_all_layers"])
    o.boundary_all_layers = r.boolean(n["boundary_all_layers"], "model.boundary_all_layers");
}

void read_cconv(const YamlReader& r, const YAML::Node& n, CconvOptions& o) {
  r.keys(n, "model", {"name", "dim", "dt", "layer_channels", "kernel_size", "radius", "out_scale"});
  o.dim = read_dim(r, n, o.dim);
  if (n["dt"]) o.dt = r.positive(n["dt"], "model.dt");
  if (n["layer_channels"]) o.layer_channels = r.integers(n["layer_channels"], "model.layer_channels", 1);
  if (n["kernel_size"]) {
    o.kernel_size = r.integers(n["kernel_size"], "model.kernel_size", 1);
    if (o.kernel_size.size() != 3) r.expected(n["kernel_size"], "model.kernel_size", "3 sizes [D, H, W]");
  }
  if (n["radius"]) o.radius = r.positive(n["radius"], "model.radius");
  if (n["out_scale"]) o.out_scale = r.positive(n["out_scale"], "model.out_scale");
}

void read_pointnet(const YamlReader& r, const YAML::Node& n, PointnetOptions& o) {
  r.keys(n, "model", {"name", "dim", "dt", "layer_channels", "radius", "out_scale", "use_acc", "normalize"});
  o.dim = read_dim(r, n, o.dim);
  if (n["dt"]) o.dt = r.positive(n["dt"], "model.dt");
  if (n["layer_channels"]) o.layer_channels = r.integers(n["layer_channels"], "model.layer_channels", 1);
  if (n["radius"]) o.radius = r.positive(n["radius"], "model.radius");
  if (n["out_scale"]) o.out_scale = r.positive(n["out_scale"], "model.out_scale");
  if (n["use_acc"]) o.use_acc = r.boolean(n["use_acc"], "model.use_acc");
  if (n["normalize"]) o.normalize = r.boolean(n["normalize"], "model.normalize");
}

void read_gns(const YamlReader& r, const YAML::Node& n, GnsOptions& o) {
  r.keys(n, "model",
         {"name", "dim", "dt", "connectivity_radius", "vel_mean", "vel_std", "acc_mean", "acc_std", "bounds", "latent",
          "hidden_layers", "message_passing_steps", "type_embedding"});
  o.dim = read_dim(r, n, o.dim);
  if (n["dt"]) o.dt = r.positive(n["dt"], "model.dt");
  if (n["connectivity_radius"])
    o.connectivity_radius = r.positive(n["connectivity_radius"], "model.connectivity_radius");
  if (n["vel_mean"]) o.vel_mean = per_axis(r, n["vel_mean"], "model.vel_mean", o.dim, false);
  if (n["vel_std"]) o.vel_std = per_axis(r, n["vel_std"], "model.vel_std", o.dim, true);
  if (n["acc_mean"]) o.acc_mean = per_axis(r, n["acc_mean"], "model.acc_mean", o.dim, false);
  if (n["acc_std"]) o.acc_std = per_axis(r, n["acc_std"], "model.acc_std", o.dim, true);
  if (n["bounds"]) {
    const YAML::Node b = n["bounds"];
    if (!b.IsSequence() || b.size() != static_cast<std::size_t>(o.dim))
      r.expected(b, "model.bounds", "one [min, max] per axis of model.dim");
    o.bounds.clear();
    for (std::size_t k = 0; k < b.size(); ++k) {
      const std::string path = "model.bounds[" + std::to_string(k) + "]";
      const std::vector<double> mm = r.numbers(b[k], path);
      if (mm.size() != 2 || !(mm[0] < mm[1])) r.expected(b[k], path, "[min, max] with min < max");
      o.bounds.emplace_back(mm[0], mm[1]);
    }
  }
  if (n["latent"]) o.latent = r.integer(n["latent"], "model.latent", 1);
  if (n["hidden_layers"]) o.hidden_layers = r.integer(n["hidden_layers"], "model.hidden_layers", 0);
  if (n["message_passing_steps"])
    o.message_passing_steps = r.integer(n["message_passing_steps"], "model.message_passing_steps", 0);
  if (n["type_embedding"]) o.type_embedding = r.integer(n["type_embedding"], "model.type_embedding", 1);
}

}  // namespace

void read_model(const YamlReader& r, const YAML::Node& m, ModelConfig& c) {
  if (!m.IsMap()) r.expected(m, "model", "a map");
  if (m["name"]) c.name = r.text(m["name"], "model.name");
  if (c.name == "dmcf")
    read_dmcf(r, m, c.dmcf);
  else if (c.name == "cconv")
    read_cconv(r, m, c.cconv);
  else if (c.name == "pointnet")
    read_pointnet(r, m, c.pointnet);
  else if (c.name == "gns")
    read_gns(r, m, c.gns);
  else
    r.expected(m["name"], "model.name", "one of dmcf, cconv, pointnet, gns");
}

}  // namespace dmcf::config
