// The hyperparameters of the PointNet baseline (shared/reference/dmcf.md 5); defaults are the WBC-SPH
// setting. Torch-free, for the config reader.
#pragma once

#include <cstdint>
#include <vector>

namespace dmcf {

struct PointnetOptions {
  int dim = 2;  // 2: z = 0; 3
  double dt = 0.0025;
  // Widths of the per-particle layers; the last is the correction: 3 (in 2D its z row is discarded) or dim.
  std::vector<int64_t> layer_channels = {64, 128, 128, 128, 128, 3};
  double radius = 0.0225;        // neighbourhood radius (the CConv baseline's)
  double out_scale = 0.0015625;  // position correction per unit of output (as the CConv baseline)
  bool use_acc = true;           // gravity as an input feature of fluid particles
  // Layers after the first average their neighbourhood (sum_j w_ij h_j / sum_j w_ij) instead of summing it,
  // so that activations do not grow by the neighbourhood's weight sum (about 4) per layer.
  bool normalize = true;
};

}  // namespace dmcf
