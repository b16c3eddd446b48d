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
train:
  iterations: 50000
  batch_size: 2
  lr: 0.001
