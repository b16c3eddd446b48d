# DMCF on Liquid3d: the reference model (shared/reference/dmcf.md 2; 275,084 parameters), the architecture
# of the published checkpoint (tests/data/external/dmcf/Liquid3d).
model:
  name: dmcf
  dim: 3
  layer_channels: [[8], [16, 8, 4], [32, 16, 8], [32]]
  out_channels: 3
  conv_kernel: [4, 4, 4]
  ascc_kernel: [6, 6, 6]
  strides: [1, 2, 4]
  particle_radii: [0.1, 0.2, 0.4]
  voxel_size: [0.025, 0.025, 0.025]
  dt: 0.02
  out_scale: [0.0078125, 0.0078125, 0.0078125]
  use_acc: false
  gravity_transform: false
