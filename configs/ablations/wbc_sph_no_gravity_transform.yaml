# Paper Table 2 ablation on WBC-SPH: no gravity normalisation (no gravity-equivariant transform).
model:
  name: dmcf
  dim: 2
  layer_channels: [[8], [16, 8, 4, 4], [32, 16, 8, 4], [32, 16, 8, 4], [32]]
  out_channels: 2
  conv_kernel: [1, 8, 8]
  ascc_kernel: [1, 8, 8]
  strides: [1, 2, 4, 8]
  particle_radii: [0.01, 0.02, 0.04, 0.08]
  voxel_size: [0.005, 0.005, 0]
  dt: 0.0025
  out_scale: [6.25e-6, 6.25e-6, 0]
  use_acc: true
  gravity_transform: false
