#include "models/gns.h"

#include <torch/torch.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "dmcf/ops.h"
#include "models/layers.h"

namespace dmcf {
namespace {

constexpr int64_t kHistory = 5;    // velocities from the 6 input frames
constexpr int64_t kNodeTypes = 2;  // 0 fluid, 1 boundary

void check_options(const GnsOptions& o) {
  const auto fail = [](const std::string& what) { throw std::invalid_argument("gns model: " + what); };
  if (o.dim != 2 && o.dim != 3) fail("dim: expected 2 or 3, got " + std::to_string(o.dim));
  if (!(o.connectivity_radius > 0) || !(o.dt > 0)) fail("connectivity_radius and dt: expected numbers > 0");
  const auto per_axis = [&](const std::vector<double>& v, const char* key, bool positive) {
    if (!v.empty() && v.size() != static_cast<size_t>(o.dim))
      fail(std::string(key) + ": expected " + std::to_string(o.dim) + " values (one per axis), got " +
           std::to_string(v.size()));
    for (double x : v)
      if (positive && !(x > 0)) fail(std::string(key) + ": expected numbers > 0");
  };
  per_axis(o.vel_mean, "vel_mean", false);
  per_axis(o.vel_std, "vel_std", true);
  per_axis(o.acc_mean, "acc_mean", false);
  per_axis(o.acc_std, "acc_std", true);
  if (!o.bounds.empty() && o.bounds.size() != static_cast<size_t>(o.dim))
    fail("bounds: expected one [min, max] per axis (" + std::to_string(o.dim) + "), got " +
         std::to_string(o.bounds.size()));
  for (const auto& [lo, hi] : o.bounds)
    if (!(lo < hi)) fail("bounds: expected min < max on every axis");
  if (o.latent < 1 || o.hidden_layers < 0 || o.message_passing_steps < 0 || o.type_embedding < 1)
    fail("latent, hidden_layers, message_passing_steps, type_embedding: expected positive sizes");
}

// Sonnet's Linear initialisation: truncated normal (2 std) with std 1/sqrt(fan_in), zero bias.
torch::nn::Linear sonnet_linear(int64_t cin, int64_t cout) {
  torch::nn::Linear d(cin, cout);
  torch::NoGradGuard no_grad;
  const double std = 1 / std::sqrt(static_cast<double>(cin));
  at::Tensor& w = d->weight;
  w.normal_(0, std);
  for (at::Tensor out = w.abs() > 2 * std; out.any().item<bool>(); out = w.abs() > 2 * std)
    w.masked_scatter_(out, at::empty({out.sum().item<int64_t>()}, w.options()).normal_(0, std));
  d->bias.zero_();
  return d;
}

// `hidden` ReLU layers of width `width`, a linear output and optionally a LayerNorm.
torch::nn::Sequential mlp(int64_t cin, int64_t width, int64_t hidden, int64_t cout, bool layer_norm) {
  torch::nn::Sequential s;
  for (int64_t l = 0; l < hidden; ++l) {
    s->push_back(sonnet_linear(l == 0 ? cin : width, width));
    s->push_back(torch::nn::ReLU());
  }
  s->push_back(sonnet_linear(hidden == 0 ? cin : width, cout));
  if (layer_norm) s->push_back(torch::nn::LayerNorm(torch::nn::LayerNormOptions({cout})));
  return s;
}

// Per-axis statistics as a [dim] tensor; `fill` where the config gives none.
at::Tensor axis_values(const std::vector<double>& v, int64_t dim, double fill, const at::TensorOptions& opts) {
  return v.empty() ? at::full({dim}, fill, opts) : at::tensor(v, opts.dtype(at::kDouble)).to(opts.dtype());
}

}  // namespace

GnsImpl::GnsImpl(GnsOptions o) : options(std::move(o)) {
  check_options(options);
  const int64_t w = options.latent, hl = options.hidden_layers;
  type_embedding_ = register_module("type_embedding", torch::nn::Embedding(kNodeTypes, options.type_embedding));
  node_encoder_ = register_module("node_encoder", mlp(node_features(), w, hl, w, true));
  edge_encoder_ = register_module("edge_encoder", mlp(options.dim + 1, w, hl, w, true));
  for (int64_t k = 0; k < options.message_passing_steps; ++k) {
    edge_processors_.push_back(register_module("edge_processor" + std::to_string(k), mlp(3 * w, w, hl, w, true)));
    node_processors_.push_back(register_module("node_processor" + std::to_string(k), mlp(2 * w, w, hl, w, true)));
  }
  decoder_ = register_module("decoder", mlp(w, w, hl, options.dim, false));
}

int64_t GnsImpl::node_features() const {
  return kHistory * options.dim + (options.bounds.empty() ? 0 : 2 * options.dim) + options.type_embedding;
}

StepResult GnsImpl::step(const SceneState& s) {
  const GnsOptions& o = options;
  const int64_t n = s.positions.size(0), d = o.dim;
  if (!s.previous.defined() || s.previous.dim() != 3 || s.previous.size(0) != kHistory || s.previous.size(1) != n ||
      s.previous.size(2) != d)
    throw std::invalid_argument("gns model: state.previous: expected the 5 earlier frames [5, " + std::to_string(n) +
                                ", " + std::to_string(d) + "], got " +
                                (s.previous.defined() ? c10::str(s.previous.sizes()) : std::string("none")));
  const auto opts = s.positions.options();
  const double R = o.connectivity_radius;

  // Boundary nodes farther than message_passing_steps * R from the fluid's bounding box cannot reach a fluid
  // node through that many edges: dropping them leaves the fluid's output unchanged.
  at::Tensor bnd = s.boundary;
  if (bnd.size(0) > 0 && n > 0) {
    const double margin = static_cast<double>(o.message_passing_steps) * R;
    const at::Tensor lo = std::get<0>(s.positions.min(0)) - margin, hi = std::get<0>(s.positions.max(0)) + margin;
    bnd = bnd.index_select(0, at::logical_and(bnd >= lo, bnd <= hi).all(1).nonzero().view({-1}));
  }
  const int64_t nb = bnd.size(0), m = n + nb;
  const at::Tensor X = at::cat({s.positions, bnd}, 0);

  // Node features: normalised velocity history (oldest first; boundary nodes at rest), clipped distances
  // to the bounds, the type embedding.
  const at::Tensor frames = at::cat({s.previous, s.positions.unsqueeze(0)}, 0);
  const at::Tensor vel = (frames.slice(0, 1) - frames.slice(0, 0, kHistory)).permute({1, 0, 2});  // [n, 5, d]
  const at::Tensor vel_all = at::cat({vel, at::zeros({nb, kHistory, d}, opts)}, 0);
  const at::Tensor vel_mean = axis_values(o.vel_mean, d, 0, opts), vel_std = axis_values(o.vel_std, d, 1, opts);
  std::vector<at::Tensor> node_parts = {((vel_all - vel_mean) / vel_std).reshape({m, kHistory * d})};
  if (!o.bounds.empty()) {
    std::vector<double> lower, upper;
    for (const auto& [lo, hi] : o.bounds) {
      lower.push_back(lo);
      upper.push_back(hi);
    }
    const at::Tensor lo = axis_values(lower, d, 0, opts), hi = axis_values(upper, d, 0, opts);
    node_parts.push_back(at::clamp(at::cat({X - lo, hi - X}, 1) / R, -1, 1));
  }
  const at::Tensor types = at::cat({at::zeros({n}, opts.dtype(at::kLong)), at::ones({nb}, opts.dtype(at::kLong))});
  node_parts.push_back(type_embedding_->forward(types));

  // Edges sender -> receiver within R, self edges included; features (x_s - x_r) / R and its norm.
  const at::Tensor X3 = pad_to3(X).contiguous();
  const ops::Neighbors nl = ops::radius_search(X3, X3, R, false, false);
  const at::Tensor counts = nl.row_splits.slice(0, 1) - nl.row_splits.slice(0, 0, -1);
  const at::Tensor receivers = at::repeat_interleave(at::arange(m, counts.options()), counts);
  const at::Tensor senders = nl.index.to(at::kLong);
  const at::Tensor rel = (X.index_select(0, senders) - X.index_select(0, receivers)) / R;
  const at::Tensor edge_in = at::cat({rel, rel.norm(2, 1, true)}, 1);

  // Encode, process (edge then node update, sum aggregation, residuals), decode the fluid nodes.
  at::Tensor nodes = node_encoder_->forward(at::cat(node_parts, 1));
  at::Tensor edges = edge_encoder_->forward(edge_in);
  for (size_t k = 0; k < edge_processors_.size(); ++k) {
    const at::Tensor de = edge_processors_[k]->forward(
        at::cat({edges, nodes.index_select(0, receivers), nodes.index_select(0, senders)}, 1));
    const at::Tensor received = at::zeros({m, de.size(1)}, de.options()).index_add(0, receivers, de);
    const at::Tensor dn = node_processors_[k]->forward(at::cat({received, nodes}, 1));
    edges = edges + de;
    nodes = nodes + dn;
  }
  const at::Tensor out = decoder_->forward(nodes.slice(0, 0, n));

  const at::Tensor acc = out * axis_values(o.acc_std, d, 1, opts) + axis_values(o.acc_mean, d, 0, opts);
  const at::Tensor last_vel = s.positions - s.previous[kHistory - 1];
  StepResult r;
  r.positions = s.positions + last_vel + acc;
  r.velocities = (r.positions - s.positions) / o.dt;
  const at::Tensor fluid_edge = at::logical_and(receivers < n, senders < n).to(at::kLong);
  r.fluid_neighbors = at::zeros({m}, fluid_edge.options()).index_add_(0, receivers, fluid_edge).slice(0, 0, n);
  return r;
}

}  // namespace dmcf
