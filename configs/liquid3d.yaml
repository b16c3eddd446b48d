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
# The training recipe of the reference implementation (tum-pbs/DMCF, configs/Liquid3d.yml). It trains
# epochs 0..50 of 1000 iterations; here 50 of them. No pre-rollout (Wmax 0).
data:
  train_split: train
  valid_split: valid
  gravity: [0, -9.81, 0]      # the data carry no gravity
train:
  iterations: 50000
  batch_size: 8
  lr_values: [1.0e-3, 5.0e-4, 2.5e-4, 1.25e-4, 6.25e-5, 3.125e-5, 1.5625e-5]
  lr_boundaries: [20000, 25000, 30000, 35000, 40000, 45000]
  adam_eps: 1.0e-6
  window: [2, 3]
  window_boundaries: [15000]
  time_blend: 200
  wmax: [0]
  wmax_boundaries: []
  max_density_error: 0.1
  noise: jitter
  noise_std: 1.0e-3           # per axis on the first frame's positions
  rotation_augmentation: true # a random rotation about y per sample
  loss_fac: 128
  loss_gamma: 0.5
  loss_neighbor_scale: 0.025
  validation_steps: 9         # the reference validates 10-frame rollouts
