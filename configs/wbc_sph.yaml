# DMCF on the WBC-SPH data set: the reference model (shared/reference/dmcf.md 2; 537,376 parameters).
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
  gravity_transform: true
# The training recipe of the reference implementation (tum-pbs/DMCF, configs/WBC-SPH.yml). It trains
# epochs 0..50 of 1000 iterations; here 50 of them.
data:
  train_split: train
  valid_split: valid
  # gravity: per scene, from the data
train:
  iterations: 50000
  batch_size: 2
  lr_values: [1.0e-3, 5.0e-4, 2.5e-4, 1.25e-4, 6.25e-5, 3.125e-5, 1.5625e-5]
  lr_boundaries: [20000, 25000, 30000, 35000, 40000, 45000]
  adam_eps: 1.0e-6
  window: [3, 5]
  window_boundaries: [15000]
  time_blend: 200
  wmax: [0, 5, 10, 20]
  wmax_boundaries: [10000, 20000, 30000]
  max_density_error: 0.2
  noise: jitter
  noise_std: 5.0e-4           # per axis (x, y) on the first frame's positions
  rotation_augmentation: false
  loss_fac: 1000
  loss_gamma: 0.5
  loss_neighbor_scale: 0.0625
  validation_steps: 49        # the reference validates 50-frame rollouts
