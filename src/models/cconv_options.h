// The hyperparameters of the CConv baseline (Ummenhofer et al. 2020; shared/reference/dmcf.md 5); defaults
// are the WBC-SPH setting (particle radius 0.005, spacing 0.01). Torch-free, for the config reader.
#pragma once

#include <cstdint>
#include <vector>

namespace dmcf {

struct CconvOptions {
  int dim = 2;  // 2: kernels of depth 1 and z = 0; 3
  double dt = 0.0025;
  // Widths of layers 0..3; layer 0 is each of conv0_fluid, conv0_obstacle and dense0 (concatenated: 3x).
  // The last is the correction: 3 (in 2D its z row is discarded) or dim.
  std::vector<int64_t> layer_channels = {32, 64, 64, 3};
  std::vector<int64_t> kernel_size = {1, 4, 4};  // [D, H, W]; the reference's [4, 4, 4] in 3D
  // Search radius 1.5 * 6 * r / 2 with r the particle radius (the reference's filter extent 1.5 * 6 * r is a
  // diameter): 0.0225 for r = 0.005.
  double radius = 0.0225;
  // The reference scales its output by 1/128 in units where the particle radius is 0.025; the same
  // correction in particle radii at r = 0.005 is (0.005 / 0.025) / 128.
  double out_scale = 0.0015625;
};

}  // namespace dmcf
