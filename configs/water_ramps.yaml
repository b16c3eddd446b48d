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
# The training recipe of the reference implementation (tum-pbs/DMCF, configs/WaterRamps.yml: the 20-step
# rollout training of the paper's WaterRamps result). It trains epochs 0..400 of 100 iterations; here 400 of
# them, so its learning-rate boundaries at 40k, 45k and 65k (1e-5, no halving) are not reached. No input noise.
data:
  train_split: train
  valid_split: valid
  gravity: [0, -9.81]         # GNS data carry no gravity
train:
  iterations: 40000
  batch_size: 16
  lr_values: [1.0e-3, 5.0e-4, 2.5e-4, 1.25e-4, 6.25e-5, 3.125e-5, 1.5625e-5, 1.0e-5]
  lr_boundaries: [20000, 25000, 30000, 35000, 40000, 45000, 65000]
  adam_eps: 1.0e-6
  window: [3, 5, 10, 20]
  window_boundaries: [5000, 10000, 15000]
  time_blend: 200
  wmax: [0, 5, 10, 20]
  wmax_boundaries: [20000, 25000, 30000]
  max_density_error: 0.1
  noise: jitter
  noise_std: 0
  rotation_augmentation: false
  loss_fac: 1000
  loss_gamma: 0.5
  loss_neighbor_scale: 0.0625
  validation_steps: 49        # the reference validates 50-frame rollouts
