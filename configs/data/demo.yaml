# A small random recipe for the demo and quick checks: spacing 0.02 in the unit square (at most ~1.9k fluid
# particles), 400 frames, 4/1/1 scenes; a couple of minutes on 2 cores.
name: demo
dim: 2
seed: 0
frames: 400
frame_dt: 0.0025
solver:
  spacing: 0.02
  sound_speed: 55
  artificial_viscosity: 0.1
random:
  splits: {train: 4, valid: 1, test: 1}
  fluids: [1, 3]
  fluid_size: [0.1, 0.5]
  obstacles: [0, 2]
  obstacle_size: [0.1, 0.3]
  gravity: [0, 14.715]
  min_particles: 50
