# The 3D variant of the random recipe in the unit cube. The spacing is 0.025 (not 0.01): at 0.01 one fluid
# block of 0.5 m^3 alone is 125k particles, beyond what the 2-core generator does in useful time.
name: wbc_sph_3d
dim: 3
seed: 0
frames: 1000
frame_dt: 0.0025
domain: [[0, 1], [0, 1], [0, 1]]
walls: true
solver:
  spacing: 0.025
  sound_speed: 55
  gamma: 7
  kernel: quintic
  artificial_viscosity: 0.1
  wall_layers: 3
limits:
  # An impact at speed U raises the density by about U / c0 for a few frames (water hammer); with c0 = 10 U_ref
  # the recipe's fastest impacts reach 0.1, so the max limit is 0.15 and the mean over the fluid catches drift.
  max_density_error: 0.15
  max_mean_density_error: 0.02
  max_mach: 0.3
  energy_rise: 0.05
  max_attempts: 20
random:
  splits: {train: 20, valid: 4, test: 2}
  fluids: [1, 3]
  fluid_size: [0.1, 0.5]
  obstacles: [0, 3]
  obstacle_size: [0.1, 0.3]
  gravity: [0, 14.715]
  min_particles: 100
