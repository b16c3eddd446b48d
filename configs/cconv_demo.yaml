# The CConv baseline for the demo (configs/data/demo.yaml: dam breaks at the WBC-SPH spacing 0.01;
# `dmcf generate --config configs/data/demo.yaml --out data/demo`). Model as configs/cconv_wbc_sph.yaml.
data:
  path: data/demo
model:
  name: cconv
  dim: 2
  dt: 0.0025
  layer_channels: [32, 64, 64, 3]
  kernel_size: [1, 4, 4]
  radius: 0.0225
  out_scale: 0.0015625
train:
  iterations: 2000
  batch_size: 2
  lr: 0.001
  lr_boundaries: [1000, 1500]
  window: [3]
  window_boundaries: []
  wmax: [0]
  wmax_boundaries: []
