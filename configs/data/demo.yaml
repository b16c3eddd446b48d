# A small random recipe for the demo and quick checks: the WBC-SPH spacing (0.01) in the unit square with 2-3
# smaller fluid volumes (about 1-2k fluid particles), 300 frames, 4/1/1 scenes: a few minutes on 2 cores.
name: demo
dim: 2
seed: 0
frames: 300
frame_dt: 0.0025
solver:
  spacing: 0.01
  sound_speed: 55
  artificial_viscosity: 0.1
limits:
  # An impact at speed U raises the density by about U / c0 for a few frames (water hammer); with c0 = 10 U_ref
  # the recipe's fastest impacts reach 0.1, so the max limit is 0.15 and the mean over the fluid catches drift.
  max_density_error: 0.15
  max_mean_density_error: 0.02
  max_mach: 0.3
  energy_rise: 0.05
  max_attempts: 20
random:
  splits: {train: 4, valid: 1, test: 1}
  fluids: [2, 3]
  fluid_size: [0.15, 0.3]
  obstacles: [0, 2]
  obstacle_size: [0.1, 0.3]
  gravity: [0, 14.715]
  min_particles: 50
