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
random:
  splits: {train: 20, valid: 4, test: 2}
  fluids: [1, 3]
  fluid_size: [0.1, 0.5]
  obstacles: [0, 3]
  obstacle_size: [0.1, 0.3]
  gravity: [0, 14.715]
  min_particles: 100
