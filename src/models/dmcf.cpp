#include "models/dmcf.h"

#include <torch/torch.h>

#include <map>
#include <stdexcept>
#include <string>
#include <utility>

#include "models/layers.h"

#include "dmcf/ops.h"

namespace dmcf {
namespace {

void check_options(const DmcfOptions& o) {
  const auto fail = [](const std::string& what) { throw std::invalid_argument("dmcf model: " + what); };
  if (o.dim != 2 && o.dim != 3) fail("dim: expected 2 or 3, got " + std::to_string(o.dim));
  if (o.layer_channels.size() < 3 || o.layer_channels[0].size() != 1)
    fail("layer_channels: expected [[preprocessing width], trunk layers..., [last]] with at least one trunk layer");
  const size_t scales = o.strides.size();
  if (scales == 0 || o.particle_radii.size() != scales)
    fail("strides and particle_radii: expected one entry per scale, got " + std::to_string(scales) + " and " +
         std::to_string(o.particle_radii.size()));
  for (size_t l = 1; l + 1 < o.layer_channels.size(); ++l)
    if (o.layer_channels[l].size() != scales)
      fail("layer_channels[" + std::to_string(l) + "]: expected one width per scale (" + std::to_string(scales) + ")");
  if (o.layer_channels.back().size() != 1) fail("layer_channels: the last layer writes scale 0 only");
  if (o.voxel_size.size() != 3 || o.out_scale.size() != 3) fail("voxel_size and out_scale: expected 3 values");
  if (o.conv_kernel.size() != 3 || o.ascc_kernel.size() != 3) fail("kernels: expected [D, H, W]");
}

ContinuousConv make_conv(const DmcfOptions& o, int64_t cin, int64_t cout, double radius) {
  return ContinuousConv(ContinuousConvOptions(cin, cout, o.conv_kernel, radius)
                            .window("poly6")
                            .coordinate_mapping("ball_to_cube_volume_preserving")
                            .interpolation("linear")
                            .align_corners(true)
                            .normalize(false));
}

// output: cconv: a trunk convolution with the ASCC's kernel size and radius onto the output channels.
ContinuousConv make_output_conv(const DmcfOptions& o, int64_t cin) {
  DmcfOptions with_kernel = o;
  with_kernel.conv_kernel = o.ascc_kernel;
  return make_conv(with_kernel, cin, o.out_channels, o.particle_radii[0]);
}

}  // namespace

at::Tensor particle_query_points(const at::Tensor& points, const std::vector<double>& voxel_size, int64_t stride) {
  if (points.size(0) == 0) return points;
  const auto opts = points.options();
  std::vector<double> divisor, gridded;  // per axis; an axis of voxel size 0 is not gridded
  for (const double v : voxel_size)
    divisor.push_back(v > 0 ? v * static_cast<double>(stride) : 1), gridded.push_back(v > 0 ? 1 : 0);
  const at::Tensor keys =
      (at::floor((points - points.mean(0)) / at::tensor(divisor, opts)) * at::tensor(gridded, opts)).to(at::kLong);
  const auto [cells, inverse, counts] = at::unique_dim(keys, 0, /*sorted=*/true, /*return_inverse=*/true, true);
  // The indices grouped by cell, ascending within a cell: each group's first entry is its lowest index.
  const at::Tensor by_cell = std::get<1>(at::sort(inverse, /*stable=*/true, 0, false));
  const at::Tensor first = by_cell.index_select(0, at::cumsum(counts, 0) - counts);
  return points.index_select(0, std::get<0>(at::sort(first)));
}

at::Tensor gravity_rotation(const at::Tensor& gravity3) {
  const at::Tensor g = gravity3.to(at::kDouble);
  const double norm = g.norm().item<double>();
  const auto opts = gravity3.options();
  if (norm == 0) return at::eye(3, opts);
  const at::Tensor a = g / norm, b = at::tensor({0.0, -1.0, 0.0}, g.options());
  const double c = at::dot(a, b).item<double>();
  if (c < -1 + 1e-12) return -at::eye(3, opts);  // gravity along +y: the reference's -I
  const at::Tensor v = at::cross(a, b, 0);
  const double vx = v[0].item<double>(), vy = v[1].item<double>(), vz = v[2].item<double>();
  const at::Tensor k = at::tensor({0.0, -vz, vy, vz, 0.0, -vx, -vy, vx, 0.0}, g.options()).view({3, 3});
  return (at::eye(3, g.options()) + k + at::mm(k, k) / (1 + c)).to(opts.dtype());
}

DmcfImpl::DmcfImpl(DmcfOptions o) : options(std::move(o)) {
  check_options(options);
  const int64_t w0 = options.layer_channels[0][0], r0_channels = 3 * w0;
  const double r0 = options.particle_radii[0];
  fluid_conv_ = register_module("fluid_convs", make_conv(options, fluid_features(), w0, r0));
  obs_conv_ = register_module("obs_convs", make_conv(options, 4, w0, r0));
  fluid_dense_ = register_module("fluid_dense", glorot_dense(fluid_features(), w0));
  obs_dense_ = register_module("obs_dense", glorot_dense(4, w0));

  std::vector<int64_t> in_channels = {r0_channels};  // layer 1 reads scale 0 only
  const size_t layers = options.layer_channels.size();
  convs_.resize(layers);
  denses_.resize(layers);
  for (size_t l = 1; l < layers; ++l) {
    const auto& out_channels = options.layer_channels[l];
    convs_[l].resize(out_channels.size());
    denses_[l].resize(out_channels.size(), torch::nn::Linear(nullptr));
    for (size_t s = 0; s < out_channels.size(); ++s) {
      for (size_t sp = 0; sp < in_channels.size(); ++sp) {
        const double radius = options.particle_radii[std::max(s, sp)];
        convs_[l][s].push_back(register_module(
            "conv" + std::to_string(l) + "_" + std::to_string(sp) + "to" + std::to_string(s),
            make_conv(options, in_channels[sp], out_channels[s], radius)));
      }
      if (s < in_channels.size())
        denses_[l][s] = register_module("dense" + std::to_string(l) + "_" + std::to_string(s),
                                        glorot_dense(in_channels[s], out_channels[s]));
    }
    in_channels = out_channels;
  }
  if (options.boundary_all_layers) {
    bnd_convs_.resize(layers);
    for (size_t l = 1; l < layers; ++l)
      for (size_t s = 0; s < options.layer_channels[l].size(); ++s)
        bnd_convs_[l].push_back(register_module("bnd_conv" + std::to_string(l) + "_to" + std::to_string(s),
                                                make_conv(options, 4, options.layer_channels[l][s],
                                                          options.particle_radii[s])));
  }
  if (options.output == DmcfOptions::Output::Cconv)
    out_conv_ = register_module("out_conv", make_output_conv(options, in_channels[0]));
  else
    ascc_ = register_module("sym_convs", AntisymmetricConv(AntisymmetricConvOptions(
                                             in_channels[0], options.out_channels, options.ascc_kernel, r0)));
}

StepResult DmcfImpl::forward(const at::Tensor& positions, const at::Tensor& velocities, const at::Tensor& gravity,
                           const at::Tensor& boundary, const at::Tensor& boundary_normals) {
  const DmcfOptions& o = options;
  const int64_t n = positions.size(0);
  const auto opts = positions.options();

  // 1. Optional gravity-equivariant frame: gravity along -y.
  at::Tensor g = pad_to3(gravity.view({1, -1})).view({3});
  const at::Tensor R = o.gravity_transform ? gravity_rotation(g) : at::eye(3, opts);
  const at::Tensor x = at::mm(pad_to3(positions), R.t()), v = at::mm(pad_to3(velocities), R.t());
  const at::Tensor bnd_all = at::mm(pad_to3(boundary), R.t()), nrm_all = at::mm(pad_to3(boundary_normals), R.t());
  g = at::mv(R, g);

  // 2. Advection (semi-implicit Euler).
  const at::Tensor v_star = v + o.dt * g;
  const at::Tensor x_star = x + o.dt * v_star;

  // 3. Boundary crop: the fluid's bounding box grown by 2 * particle_radii[-1].
  at::Tensor bnd = bnd_all, nrm = nrm_all;
  if (bnd_all.size(0) > 0 && n > 0) {
    const double margin = 2 * o.particle_radii.back();
    const at::Tensor lo = std::get<0>(x_star.min(0)) - margin, hi = std::get<0>(x_star.max(0)) + margin;
    const at::Tensor keep = at::logical_and(bnd_all >= lo, bnd_all <= hi).all(1).nonzero().view({-1});
    bnd = bnd_all.index_select(0, keep);
    nrm = nrm_all.index_select(0, keep);
  }
  const int64_t nb = bnd.size(0);

  // 4. Features: fluid [1, v*, g], boundary [1, n].
  std::vector<at::Tensor> fluid_parts = {at::ones({n, 1}, opts), v_star};
  if (o.use_acc) fluid_parts.push_back(g.view({1, 3}).expand({n, 3}));
  const at::Tensor fluid_feats = at::cat(fluid_parts, 1);
  const at::Tensor bnd_feats = at::cat({at::ones({nb, 1}, opts), nrm}, 1);

  // 5. Type-aware preprocessing onto all points P = [x*; b]. Its fluid and boundary convolutions read the
  // two parts of the list P -> P within r0, which the trunk's scale-0 layers and the ASCC read too: one
  // search for all of them.
  const at::Tensor P = at::cat({x_star, bnd}, 0);
  NeighborList p_to_p = fluid_conv_->neighbors(P, P);
  fluid_conv_->add_corners(p_to_p, P, P);
  const at::Tensor h0 =
      at::cat({forward_parts(*fluid_conv_, *obs_conv_, fluid_feats, bnd_feats, P, P, p_to_p),
               at::cat({fluid_dense_->forward(fluid_feats), obs_dense_->forward(bnd_feats)}, 0)},
              1);

  // 6. Trunk over the scales; one neighbour search per (input scale, output scale) pair.
  std::vector<at::Tensor> points = {P};
  for (int64_t s = 1; s < num_scales(); ++s)
    points.push_back(o.query_points == DmcfOptions::QueryPoints::Voxel
                         ? ops::query_points(P, o.voxel_size, o.strides[s])
                         : particle_query_points(P, o.voxel_size, o.strides[s]));
  // The pair (s', s) fixes both point sets and the radius particle_radii[max(s, s')]: search each once (the
  // pair (s, s') has the same edges: on the CPU its list is transposed instead), and compute its
  // interpolation corners once for every layer between the two scales (all trunk convolutions share the
  // kernel and its settings).
  std::map<std::pair<size_t, size_t>, NeighborList> lists;
  lists.emplace(std::make_pair(size_t(0), size_t(0)), std::move(p_to_p));  // the trunk's radius at scale 0 is r0
  const auto neighbors = [&](size_t sp, size_t s, const ContinuousConv& conv) -> const NeighborList& {
    auto it = lists.find({sp, s});
    if (it == lists.end()) {
      const auto reverse = lists.find({s, sp});
      NeighborList list =
          reverse != lists.end() && P.is_cpu()
              ? transposed(reverse->second, points[s].size(0))
              : find_neighbors(points[sp], points[s], o.particle_radii[std::max(s, sp)], Window::Poly6, false);
      conv->add_corners(list, points[sp], points[s]);
      it = lists.emplace(std::make_pair(sp, s), std::move(list)).first;
    }
    return it->second;
  };
  std::vector<NeighborList> bnd_lists;  // boundary_all_layers: boundary -> scale s, radius particle_radii[s]
  if (o.boundary_all_layers)
    for (size_t s = 0; s < points.size(); ++s) {
      bnd_lists.push_back(find_neighbors(bnd, points[s], o.particle_radii[s], Window::Poly6, false));
      bnd_convs_[1][s]->add_corners(bnd_lists.back(), bnd, points[s]);
    }
  std::vector<at::Tensor> h = {h0}, relu_h = {at::relu(h0)};
  for (size_t l = 1; l < convs_.size(); ++l) {
    std::vector<at::Tensor> next, next_relu;
    for (size_t s = 0; s < convs_[l].size(); ++s) {
      // The layers onto scale s summed in place into the first one's output (no layer's backward reads its
      // output), their biases added once.
      at::Tensor out, bias;
      const auto add_bias = [&](const at::Tensor& b) {
        if (b.defined()) bias = bias.defined() ? bias + b : b;
      };
      const auto add = [&](const at::Tensor& y) { out = out.defined() ? out.add_(y) : y; };
      for (size_t sp = 0; sp < convs_[l][s].size(); ++sp) {
        ContinuousConv& conv = convs_[l][s][sp];
        add(conv->convolve(relu_h[sp], points[sp], points[s], &neighbors(sp, s, conv)));
        add_bias(conv->bias);
      }
      if (o.boundary_all_layers) {
        add(bnd_convs_[l][s]->convolve(bnd_feats, bnd, points[s], &bnd_lists[s]));
        add_bias(bnd_convs_[l][s]->bias);
      }
      if (!denses_[l][s].is_empty()) {
        add_linear_product(out, relu_h[s], denses_[l][s]->weight);
        add_bias(denses_[l][s]->bias);
      }
      const bool residual = s < h.size() && h[s].size(1) == out.size(1);  // where widths match
      next_relu.push_back(finish_layer(out, bias, residual ? h[s] : at::Tensor()));
      next.push_back(out);
    }
    h = std::move(next);
    relu_h = std::move(next_relu);
  }

  // 7.-8. ASCC over fluid and boundary particles; boundary rows are dropped from the correction.
  // (output: cconv writes the fluid rows only.)
  const NeighborList& p0 = lists.at({0, 0});
  at::Tensor o3;
  if (o.output == DmcfOptions::Output::Ascc) {
    const NeighborList ascc_list = ascc_->neighbors(P, &p0);
    o3 = pad_to3(ascc_->forward(relu_h[0], P, &ascc_list));
  } else {
    o3 = pad_to3(out_conv_->forward(relu_h[0], P, x_star));
  }
  const at::Tensor corrections = o3 * at::tensor(o.out_scale, opts).view({1, 3});
  const at::Tensor x_new = x_star + corrections.slice(0, 0, n);

  StepResult step;
  // Back to the caller's frame (R is orthogonal) and dimension.
  const at::Tensor x_out = at::mm(x_new, R);
  step.positions = x_out.slice(1, 0, o.dim);
  step.velocities = ((x_out - pad_to3(positions)) / o.dt).slice(1, 0, o.dim);
  step.corrections = at::mm(corrections, R);
  // 9. Fluid neighbours of each fluid particle within r0, itself included: P -> P's first n rows, sources below n.
  step.fluid_neighbors = count_sources_below(p0, n, n);
  return step;
}

}  // namespace dmcf
