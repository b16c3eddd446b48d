# The GNS baseline (Sanchez-Gonzalez et al. 2020; shared/reference/formats.md 1.5) on the WBC-SPH setting:
# spacing 0.01, dt 0.0025; 6 input frames, 10 message-passing steps, latent 128. Velocities and accelerations
# are finite differences in position units per step.
data:
  path: data/wbc
model:
  name: gns
  dim: 2
  dt: 0.0025
  connectivity_radius: 0.02  # 2 particle spacings, as GNS's water data sets
  # vel_mean, vel_std, acc_mean, acc_std (per axis, position units per step) are left out: `dmcf train` takes
  # them from the data set's metadata (GNS's metadata.json, or what our writers computed from the data).
  bounds: [[0, 1], [0, 1]]   # the unit-square box
  latent: 128
  hidden_layers: 2
  message_passing_steps: 10
  type_embedding: 16
train:
  iterations: 50000
  batch_size: 2
  lr: 0.0001
  # GNS's training noise (formats.md 1.5): a random walk on the 5 input velocities, std 6.7e-4 at the last.
  noise: random_walk
  noise_std: 6.7e-4
