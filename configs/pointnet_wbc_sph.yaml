# The PointNet baseline (shared/reference/dmcf.md 5) on the WBC-SPH setting: particle radius 0.005 (spacing
# 0.01), dt 0.0025, gravity per scene from the data. Each layer pools over the particle's neighbourhood with
# a poly6 window (the first by a weighted sum, the others by a weighted mean: normalize); boundary samples
# take part as neighbours with a type flag.
data:
  path: data/wbc
model:
  name: pointnet
  dim: 2
  dt: 0.0025
  layer_channels: [64, 128, 128, 128, 128, 3]  # the last is the correction; 2D drops z
  radius: 0.0225          # the CConv baseline's neighbourhood (about 13 neighbours at rest)
  out_scale: 0.0015625    # as the CConv baseline
  use_acc: true           # gravity as an input feature (it varies per scene)
  normalize: true
# The training recipe of the reference implementation (tum-pbs/DMCF, configs/other/pointnet.yml): epochs 0..50 of 1000
# iterations there, 50 of them here.
train:
  iterations: 50000
  batch_size: 2
  lr_values: [1.0e-3, 5.0e-4, 2.5e-4, 1.25e-4, 6.25e-5, 3.125e-5, 1.5625e-5]
  lr_boundaries: [20000, 25000, 30000, 35000, 40000, 45000]
  adam_eps: 1.0e-6
  window: [3, 5]
  window_boundaries: [15000]
  time_blend: 200
  wmax: [0]                   # no pre-rollout
  wmax_boundaries: []
  noise: jitter
  noise_std: 5.0e-4           # per axis (x, y) on the first frame's positions
  rotation_augmentation: false
  loss_fac: 1000
  loss_gamma: 0.5
  loss_neighbor_scale: 0.0625
  validation_steps: 49        # the reference validates 50-frame rollouts
