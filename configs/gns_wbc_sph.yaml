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
  # Normalisation statistics: estimates for the WBC-SPH scale (speeds ~0.5 m/s: 1.25e-3 per step; g dt^2 =
  # 6.1e-5 per step, pressure forces a few g). Replace them by the data set's metadata.json values.
  vel_mean: [0, 0]
  vel_std: [0.00125, 0.00125]
  acc_mean: [0, 0]
  acc_std: [0.0002, 0.0002]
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
