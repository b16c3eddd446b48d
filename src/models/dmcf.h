// The DMCF network (Prantl et al. 2022; shared/reference/dmcf.md 1-2): type-aware preprocessing, a
// multi-scale CConv trunk and an antisymmetric output layer whose position corrections sum to zero over
// fluid and boundary particles. DmcfOptions' ablation switches (the paper's Table 2) replace or extend parts.
#pragma once

#include <torch/nn/module.h>
#include <torch/nn/modules/container/moduledict.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include <vector>

#include "models/dmcf_options.h"
#include "models/step_model.h"
#include "modules/continuous_conv.h"

namespace dmcf {

class DmcfImpl : public StepModel {
 public:
  explicit DmcfImpl(DmcfOptions options);

  // One time step. positions, velocities [N, dim]; gravity [dim]; boundary points and normals [Nb, dim]
  // (Nb may be 0).
  StepResult forward(const at::Tensor& positions, const at::Tensor& velocities, const at::Tensor& gravity,
                     const at::Tensor& boundary, const at::Tensor& boundary_normals);

  StepResult step(const SceneState& s) override {
    return forward(s.positions, s.velocities, s.gravity, s.boundary, s.boundary_normals);
  }
  int dim() const override { return options.dim; }
  double dt() const override { return options.dt; }
  double radius() const override { return options.particle_radii[0]; }

  const DmcfOptions options;

 private:
  int64_t num_scales() const { return static_cast<int64_t>(options.strides.size()); }
  int64_t fluid_features() const { return options.use_acc ? 7 : 4; }

  ContinuousConv fluid_conv_{nullptr}, obs_conv_{nullptr};
  torch::nn::Linear fluid_dense_{nullptr}, obs_dense_{nullptr};
  // convs_[l][s][s']: trunk layer l (from 1), output scale s, input scale s'; denses_[l][s] same-scale.
  std::vector<std::vector<std::vector<ContinuousConv>>> convs_;
  std::vector<std::vector<torch::nn::Linear>> denses_;
  AntisymmetricConv ascc_{nullptr};
  ContinuousConv out_conv_{nullptr};  // output: cconv, in place of ascc_
  // boundary_all_layers: bnd_convs_[l][s], boundary features onto output scale s of trunk layer l (from 1).
  std::vector<std::vector<ContinuousConv>> bnd_convs_;
};
TORCH_MODULE(Dmcf);

// query_points: particles: the points of lowest index, one per occupied cell of the voxel lattice of
// `stride` (cells voxel_size * stride, origin the mean of all points, axes of voxel size 0 not gridded), in
// index order: a subset of `points` [N, 3].
at::Tensor particle_query_points(const at::Tensor& points, const std::vector<double>& voxel_size, int64_t stride);

// The rotation that maps gravity's direction onto (0, -1, 0) (Rodrigues; -I when antiparallel; I for zero
// gravity), as a [3, 3] matrix R applied as x R^T.
at::Tensor gravity_rotation(const at::Tensor& gravity3);

}  // namespace dmcf
