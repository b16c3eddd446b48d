# The CConv baseline (Ummenhofer et al. 2020; shared/reference/dmcf.md 5) on the WBC-SPH setting: particle
# radius r = 0.005 (spacing 0.01), dt 0.0025, gravity per scene from the data. 2D: kernels of depth 1, z = 0.
data:
  path: data/wbc
model:
  name: cconv
  dim: 2
  dt: 0.0025
  layer_channels: [32, 64, 64, 3]  # conv0_fluid/conv0_obstacle/dense0 (concatenated: 96), conv1-3; 2D drops z
  kernel_size: [1, 4, 4]           # the reference's [4, 4, 4] with depth 1
  radius: 0.0225                   # 1.5 * 6 * r / 2
  # The reference's 1/128 is in units of particle radius 0.025; the same correction in particle radii:
  # (0.005 / 0.025) / 128.
  out_scale: 0.0015625
# The training recipe of the reference implementation (tum-pbs/DMCF, configs/cconv.yml): epochs 0..50 of 1000
# iterations there, 50 of them here.
train:
  iterations: 50000
  batch_size: 2
  lr_values: [1.0e-3, 5.0e-4, 2.5e-4, 1.25e-4, 6.25e-5, 3.125e-5, 1.5625e-5]
  lr_boundaries: [20000, 25000, 30000, 35000, 40000, 45000]
  adam_eps: 1.0e-6
  window: [2]                 # two steps throughout, no pre-rollout
  window_boundaries: []
  wmax: [0]
  wmax_boundaries: []
  noise: jitter
  noise_std: 5.0e-4           # per axis (x, y) on the first frame's positions
  rotation_augmentation: false
  loss_fac: 1000
  loss_gamma: 0.5
  loss_neighbor_scale: 0.0625
  validation_steps: 49        # the reference validates 50-frame rollouts
