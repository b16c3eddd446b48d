# A data set in seconds, for `scripts/demo.sh --tiny` and the command tests: one tiny drop scene per split
# (2D, 24 frames of 2.5 ms).
name: demo_tiny
dim: 2
seed: 1
frames: 24
frame_dt: 0.0025
solver: {spacing: 0.01, sound_speed: 55, artificial_viscosity: 0.1}
random:
  splits: {train: 1, valid: 1, test: 1}
  fluids: [1, 1]
  fluid_size: [0.08, 0.1]
  obstacles: [0, 0]
  gravity: [0, 14.715]
  min_particles: 20
