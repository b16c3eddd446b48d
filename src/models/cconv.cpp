#include "models/cconv.h"

#include <torch/torch.h>

#include <stdexcept>
#include <string>

#include "models/layers.h"

namespace dmcf {
namespace {

void check_options(const CconvOptions& o) {
  const auto fail = [](const std::string& what) { throw std::invalid_argument("cconv model: " + what); };
  if (o.dim != 2 && o.dim != 3) fail("dim: expected 2 or 3, got " + std::to_string(o.dim));
  if (o.layer_channels.size() < 2) fail("layer_channels: expected at least 2 layers");
  const int64_t last = o.layer_channels.back();
  if (last != 3 && last != o.dim)
    fail("layer_channels: the last layer is the correction, expected 3 or dim channels, got " + std::to_string(last));
  if (o.kernel_size.size() != 3) fail("kernel_size: expected [D, H, W]");
  if (!(o.radius > 0) || !(o.dt > 0)) fail("radius and dt: expected numbers > 0");
}

ContinuousConv make_conv(const CconvOptions& o, int64_t cin, int64_t cout, bool ignore_query_points) {
  return ContinuousConv(ContinuousConvOptions(cin, cout, o.kernel_size, o.radius)
                            .window("poly6")
                            .coordinate_mapping("ball_to_cube_volume_preserving")
                            .interpolation("linear")
                            .align_corners(true)
                            .normalize(false)
                            .ignore_query_points(ignore_query_points));
}

}  // namespace

CconvImpl::CconvImpl(CconvOptions o) : options(std::move(o)) {
  check_options(options);
  const auto& ch = options.layer_channels;
  conv0_fluid_ = register_module("conv0_fluid", make_conv(options, 4, ch[0], true));
  conv0_obstacle_ = register_module("conv0_obstacle", make_conv(options, 3, ch[0], true));
  dense0_ = register_module("dense0_fluid", glorot_dense(4, ch[0]));
  int64_t in = 3 * ch[0];
  for (size_t l = 1; l < ch.size(); ++l) {
    convs_.push_back(register_module("conv" + std::to_string(l), make_conv(options, in, ch[l], true)));
    denses_.push_back(register_module("dense" + std::to_string(l), glorot_dense(in, ch[l])));
    in = ch[l];
  }
}

StepResult CconvImpl::step(const SceneState& s) {
  const CconvOptions& o = options;
  const int64_t n = s.positions.size(0);
  const at::Tensor x = pad_to3(s.positions), v = pad_to3(s.velocities);
  const at::Tensor g = pad_to3(s.gravity.view({1, -1}));

  // Trapezoidal advection of the reference.
  const at::Tensor v_star = v + o.dt * g;
  const at::Tensor x_star = x + o.dt * (v + v_star) / 2;

  const at::Tensor fluid_feats = at::cat({at::ones({n, 1}, x.options()), v_star}, 1);
  const at::Tensor box = pad_to3(s.boundary), box_normals = pad_to3(s.boundary_normals);
  // One fluid-to-fluid list (the query point itself excluded) serves conv0_fluid and every later layer.
  const NeighborList fluid = conv0_fluid_->neighbors(x_star, x_star);
  at::Tensor h = at::cat({conv0_obstacle_->forward(box_normals, box, x_star),
                          conv0_fluid_->forward(fluid_feats, x_star, x_star, &fluid), dense0_->forward(fluid_feats)},
                         1);
  for (size_t l = 0; l < convs_.size(); ++l) {
    const at::Tensor in = at::relu(h);
    at::Tensor out = convs_[l]->forward(in, x_star, x_star, &fluid) + denses_[l]->forward(in);
    if (out.size(1) == h.size(1)) out = out + h;  // residual where widths match
    h = out;
  }

  const at::Tensor dx = pad_to3(h) * o.out_scale;
  const at::Tensor x_new = x_star + dx;
  StepResult r;
  r.positions = x_new.slice(1, 0, o.dim);
  r.velocities = ((x_new - x) / o.dt).slice(1, 0, o.dim);
  // The list excludes the particle itself: add it back.
  r.fluid_neighbors = fluid.row_splits.slice(0, 1) - fluid.row_splits.slice(0, 0, n) + 1;
  return r;
}

}  // namespace dmcf
