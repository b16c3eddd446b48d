#include "models/pointnet.h"

#include <torch/torch.h>

#include <stdexcept>
#include <string>

#include "models/layers.h"

#include "modules/neighbors.h"

namespace dmcf {
namespace {

void check_options(const PointnetOptions& o) {
  const auto fail = [](const std::string& what) { throw std::invalid_argument("pointnet model: " + what); };
  if (o.dim != 2 && o.dim != 3) fail("dim: expected 2 or 3, got " + std::to_string(o.dim));
  if (o.layer_channels.empty()) fail("layer_channels: expected at least one layer");
  const int64_t last = o.layer_channels.back();
  if (last != 3 && last != o.dim)
    fail("layer_channels: the last layer is the correction, expected 3 or dim channels, got " + std::to_string(last));
  if (!(o.radius > 0) || !(o.dt > 0)) fail("radius and dt: expected numbers > 0");
}

// The neighbourhood of every point of P as edges (receiver i, sender j) with window weights.
struct Edges {
  at::Tensor receivers, senders;  // [E] int64
  at::Tensor weights;             // [E, 1]
  at::Tensor weight_sums;         // [M, 1] sum_j w_ij (> 0: each point is its own neighbour)
};

Edges neighbourhood(const at::Tensor& points, double radius) {
  const NeighborList nl = find_neighbors(points, points, radius, Window::Poly6, false);
  Edges e;
  const at::Tensor counts = nl.row_splits.slice(0, 1) - nl.row_splits.slice(0, 0, -1);
  e.receivers = at::repeat_interleave(at::arange(points.size(0), counts.options()), counts);
  e.senders = nl.index.to(at::kLong);
  e.weights = nl.importance.view({-1, 1});
  e.weight_sums = at::zeros({points.size(0), 1}, points.options()).index_add_(0, e.receivers, e.weights);
  return e;
}

// sum_j w_ij values_e over each receiver's edges.
at::Tensor pool(const Edges& e, const at::Tensor& edge_values, int64_t points) {
  return at::zeros({points, edge_values.size(1)}, edge_values.options())
      .index_add(0, e.receivers, e.weights * edge_values);
}

}  // namespace

PointnetImpl::PointnetImpl(PointnetOptions o) : options(std::move(o)) {
  check_options(options);
  int64_t in = input_features();
  for (size_t l = 0; l < options.layer_channels.size(); ++l) {
    denses_.push_back(register_module("dense" + std::to_string(l), glorot_dense(in, options.layer_channels[l])));
    in = options.layer_channels[l];
  }
}

StepResult PointnetImpl::step(const SceneState& s) {
  const PointnetOptions& o = options;
  const int64_t n = s.positions.size(0);
  const at::Tensor x = pad_to3(s.positions), v = pad_to3(s.velocities), g = pad_to3(s.gravity.view({1, -1}));
  const at::Tensor b = pad_to3(s.boundary), normals = pad_to3(s.boundary_normals);
  const int64_t nb = b.size(0), m = n + nb;
  const auto opts = x.options();

  // DMCF's advection (semi-implicit Euler).
  const at::Tensor v_star = v + o.dt * g;
  const at::Tensor x_star = x + o.dt * v_star;

  // Per-point features: type flags, then the fluid's velocity (and gravity) and the boundary's normal.
  std::vector<at::Tensor> fluid = {at::ones({n, 1}, opts), at::zeros({n, 1}, opts), v_star, at::zeros({n, 3}, opts)};
  std::vector<at::Tensor> bnd = {at::zeros({nb, 1}, opts), at::ones({nb, 1}, opts), at::zeros({nb, 3}, opts), normals};
  if (o.use_acc) {
    fluid.push_back(g.expand({n, 3}));
    bnd.push_back(at::zeros({nb, 3}, opts));
  }
  const at::Tensor feats = at::cat({at::cat(fluid, 1), at::cat(bnd, 1)}, 0);
  const at::Tensor P = at::cat({x_star, b}, 0);
  const Edges e = neighbourhood(P, o.radius);

  // Layer 1 sees each neighbour: its offset relative to the radius and its features.
  const at::Tensor edge_inputs = at::cat(
      {(P.index_select(0, e.senders) - P.index_select(0, e.receivers)) / o.radius, feats.index_select(0, e.senders)},
      1);
  at::Tensor h = pool(e, denses_[0]->forward(edge_inputs), m);
  for (size_t l = 1; l < denses_.size(); ++l) {
    at::Tensor out = pool(e, denses_[l]->forward(at::relu(h)).index_select(0, e.senders), m);
    if (o.normalize) out = out / e.weight_sums;
    if (out.size(1) == h.size(1)) out = out + h;  // residual where widths match
    h = out;
  }

  const at::Tensor dx = pad_to3(h.slice(0, 0, n)) * o.out_scale;
  const at::Tensor x_new = x_star + dx;
  StepResult r;
  r.positions = x_new.slice(1, 0, o.dim);
  r.velocities = ((x_new - x) / o.dt).slice(1, 0, o.dim);
  // Fluid senders of the fluid rows, the particle itself included.
  const at::Tensor fluid_edge = at::logical_and(e.receivers < n, e.senders < n).to(at::kLong);
  r.fluid_neighbors = at::zeros({m}, fluid_edge.options()).index_add_(0, e.receivers, fluid_edge).slice(0, 0, n);
  return r;
}

}  // namespace dmcf
