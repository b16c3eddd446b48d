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
train:
  iterations: 50000
  batch_size: 2
  lr: 0.001
