# DMCF on WaterRamps (GNS data): the reference model (shared/reference/dmcf.md 2; 469,036 parameters).
model:
  name: dmcf
  dim: 2
  layer_channels: [[8], [16, 8, 4], [32, 16, 8], [32, 16, 8], [32]]
  out_channels: 2
  conv_kernel: [1, 8, 8]
  ascc_kernel: [1, 8, 8]
  strides: [1, 2, 4]
  particle_radii: [0.02, 0.04, 0.08]
  voxel_size: [0.01, 0.01, 0]
  dt: 0.0025
  out_scale: [1.0e-4, 1.0e-4, 0]
  use_acc: false
  gravity_transform: false
