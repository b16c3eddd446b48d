# The demo DMCF model (scripts/demo.sh): the WBC-SPH network (configs/wbc_sph.yaml) trained briefly on the
# small demo data set (configs/data/demo.yaml, dam breaks: `dmcf generate --config configs/data/demo.yaml
# --out data/demo`). Two changes to the network:
# - particle_radii and voxel_size doubled to the demo data's particle spacing (0.01 m): with WBC-SPH's values
#   the finest search radius equals the spacing, where the poly6 window gives resting neighbours zero weight,
#   and the column collapsed onto the floor and leaked through it. After these 600 iterations (2 threads,
#   one run each) the test-split mean distance was 0.066 with the doubled radii and 0.52 without (CConv
#   baseline 0.082, advection 0.89).
# - out_scale 1e-4 (WaterRamps' value) instead of WBC-SPH's dt^2 = 6.25e-6, which asks the output for values
#   ~16x larger (0.31 against 0.70 with the WBC-SPH radii, one run each, 1 thread).
data:
  path: data/demo
model:
  name: dmcf
  dim: 2
  layer_channels: [[8], [16, 8, 4, 4], [32, 16, 8, 4], [32, 16, 8, 4], [32]]
  out_channels: 2
  conv_kernel: [1, 8, 8]
  ascc_kernel: [1, 8, 8]
  strides: [1, 2, 4, 8]
  particle_radii: [0.02, 0.04, 0.08, 0.16]
  voxel_size: [0.01, 0.01, 0]
  dt: 0.0025
  out_scale: [1e-4, 1e-4, 0]
  use_acc: true
  gravity_transform: true
train:
  iterations: 600
  batch_size: 2
  lr: 1e-3
  lr_boundaries: [400]
  window: [2, 3]
  window_boundaries: [200]
  time_blend: 50
  wmax: [0, 2]
  wmax_boundaries: [300]
  noise_std: 5e-4
  checkpoint_every: 100
  validate_every: 100
  validation_steps: 50
