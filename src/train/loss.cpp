// The loss of `dmcf train`: the position loss, the Wmax pre-rollout with its density-threshold early stop and
// the loss of a sample's window (with its rotation and input noise).
#include "train/trainer.h"

#include <ATen/ATen.h>
#include <ATen/core/grad_mode.h>

#include <cmath>

#include "models/layers.h"
#include "modules/neighbors.h"

namespace dmcf::train {
namespace {

at::Tensor rotate(const at::Tensor& x, const at::Tensor& rotation) {
  return rotation.defined() && x.defined() ? at::matmul(x, rotation.t()) : x;
}

SceneState rotated(SceneState s, const at::Tensor& r) {
  s.positions = rotate(s.positions, r);
  s.velocities = rotate(s.velocities, r);
  s.previous = rotate(s.previous, r);
  s.gravity = rotate(s.gravity.view({1, -1}), r).view({-1});
  s.boundary = rotate(s.boundary, r);
  s.boundary_normals = rotate(s.boundary_normals, r);
  return s;
}

}  // namespace

at::Tensor position_loss(const at::Tensor& predicted, const at::Tensor& truth, const at::Tensor& fluid_neighbors,
                         const config::TrainConfig& c) {
  const at::Tensor weight = at::exp(-c.loss_neighbor_scale * fluid_neighbors.to(predicted.scalar_type()));
  const at::Tensor d2 = (truth - predicted).square().sum(1);
  return c.loss_fac * (weight * at::pow(d2 + 1e-9, c.loss_gamma)).mean();
}

double max_density(const at::Tensor& fluid, const at::Tensor& boundary, double r0) {
  const at::Tensor queries = pad_to3(fluid);  // the search works in 3D
  const at::Tensor points = boundary.size(0) ? at::cat({queries, pad_to3(boundary)}, 0) : queries;
  const NeighborList nl = find_neighbors(points, queries, r0, Window::Poly6, false);
  const at::Tensor rows = at::repeat_interleave(nl.row_splits.slice(0, 1) - nl.row_splits.slice(0, 0, -1));
  const at::Tensor rho = at::zeros({fluid.size(0)}, nl.importance.options()).index_add_(0, rows, nl.importance);
  return rho.numel() ? rho.max().item<double>() : 0.0;
}

int64_t pre_rollout(int64_t w, double threshold, const std::function<double()>& step) {
  double previous = 0;
  for (int64_t k = 0; k < w; ++k) {
    const double e = step();
    if (e > threshold && e > previous) return k + 1;
    previous = e;
  }
  return w;
}

WindowLoss window_loss(StepModel& model, const Sample& sample, const std::vector<double>& weights,
                       const InputNoise& noise, const config::TrainConfig& c, const at::Tensor& rotation) {
  const scene::Scene& s = *sample.scene;
  const c10::Device device = device_of(model);
  SceneState st = rotated(s.state(sample.start, model.input_frames()), rotation);
  add_noise(st, noise);
  st = on_device(st, device);
  // Ground-truth frame t, turned as the sample, on the model's device.
  const auto truth = [&](int64_t t) { return rotate(s.positions[t], rotation).to(device); };
  int64_t t = sample.start;
  WindowLoss out;
  {
    at::NoGradGuard no_grad;
    out.pre_steps = pre_rollout(sample.pre_steps, c.max_density_error, [&] {
      st = scene::advance(st, model.step(st));
      ++t;
      const double rho_gt = max_density(truth(t), st.boundary, model.radius());
      return std::abs(1 - max_density(st.positions, st.boundary, model.radius()) / rho_gt);
    });
  }
  for (int64_t n = 0; n < sample.window; ++n) {
    const StepResult r = model.step(st);
    const at::Tensor l =
        weights[std::size_t(n)] * position_loss(r.positions, truth(t + n + 1), r.fluid_neighbors, c);
    out.loss = out.loss.defined() ? out.loss + l : l;
    st = scene::advance(st, r);
  }
  return out;
}

}  // namespace dmcf::train
