// The hyperparameters of the DMCF network (shared/reference/dmcf.md 2); defaults are the WBC-SPH model.
// Torch-free, so that config readers can fill it without compiling torch.
#pragma once

#include <cstdint>
#include <vector>

namespace dmcf {

struct DmcfOptions {
  int dim = 2;  // 2: kernels of depth 1 and z = 0; 3
  // Channels per trunk layer and output scale. The first entry holds the preprocessing width (8 per
  // branch in the reference); the last layer writes scale 0 only.
  std::vector<std::vector<int64_t>> layer_channels = {{8}, {16, 8, 4, 4}, {32, 16, 8, 4}, {32, 16, 8, 4}, {32}};
  int64_t out_channels = 2;                         // the ASCC output: 2 (2D) or 3
  std::vector<int64_t> conv_kernel = {1, 8, 8};     // [D, H, W]
  std::vector<int64_t> ascc_kernel = {1, 8, 8};     // [D, H, W], H even
  std::vector<int64_t> strides = {1, 2, 4, 8};      // per scale; scale 0 is the particles themselves
  std::vector<double> particle_radii = {0.01, 0.02, 0.04, 0.08};  // search radius per scale
  std::vector<double> voxel_size = {0.005, 0.005, 0};             // per axis; 0: not gridded
  double dt = 0.0025;
  std::vector<double> out_scale = {6.25e-6, 6.25e-6, 0};  // per axis, applied to the ASCC output
  bool use_acc = true;            // gravity as an input feature of fluid particles
  bool gravity_transform = true;  // rotate each scene so that gravity points along -y

  // The ablations of the paper's Table 2 (defaults: the reference network).
  enum class Output { Ascc, Cconv };
  // Ascc: corrections sum to zero. Cconv: a plain CConv (ascc_kernel, radius particle_radii[0], poly6, bias)
  // from all points onto the fluid particles, so momentum is not conserved.
  Output output = Output::Ascc;
  enum class QueryPoints { Voxel, Particles };
  // Voxel: the coarse scales are voxel-lattice points (cconv.md 5). Particles: per cell of the same lattice
  // (size voxel_size * stride, centred on the mean of all points) the point of lowest index in [x*; b].
  QueryPoints query_points = QueryPoints::Voxel;
  // The boundary features [1, n] also enter every trunk layer: a CConv from the boundary particles onto each
  // output scale s (radius particle_radii[s]), added to the layer's sum.
  bool boundary_all_layers = false;
};

}  // namespace dmcf
