# The WBC-SPH-like 2D recipe (sph.md 2): unit square box, particle radius 0.005 (spacing 0.01), 1-3 random
# fluid boxes/discs, 0-3 random obstacles (rotated boxes, discs), gravity of random direction and magnitude up
# to 1.5 g, frames every 2.5 ms, 3200 frames and 50/10/5 scenes as the paper; the test split adds the
# hydrostatic tanks and the two colliding drops.
name: wbc_sph_2d
dim: 2
seed: 0
frames: 3200
frame_dt: 0.0025
domain: [[0, 1], [0, 1]]
walls: true
solver:
  spacing: 0.01
  density: 1000
  sound_speed: 55         # 10 x sqrt(2 x 1.5 g x 1 m)
  gamma: 7
  kernel: quintic
  smoothing_ratio: 1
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
  splits: {train: 50, valid: 10, test: 5}
  fluids: [1, 3]
  fluid_size: [0.1, 0.5]
  obstacles: [0, 3]
  obstacle_size: [0.05, 0.3]
  gravity: [0, 14.715]
  min_particles: 100
scenes:
  - name: hydrostatic_10cm
    split: test
    gravity: [0, -9.81]
    fluids:
      - box: {min: [0, 0], max: [1, 0.1]}
  - name: hydrostatic_25cm
    split: test
    gravity: [0, -9.81]
    fluids:
      - box: {min: [0, 0], max: [1, 0.25]}
  # In the box like every scene of the data set: without walls the sheet that the collision squeezes out
  # sideways leaves the unit box after 0.9 s (drops.yaml runs the wall-less collision for 0.5 s).
  - name: drops_no_gravity
    split: test
    fluids:
      - ball: {center: [0.35, 0.5], radius: 0.08}
        velocity: [0.5, 0]
      - ball: {center: [0.65, 0.5], radius: 0.08}
        velocity: [-0.5, 0]
  - name: drops_gravity
    split: test
    gravity: [0, -9.81]
    fluids:
      - ball: {center: [0.35, 0.6], radius: 0.08}
        velocity: [0.5, 0]
      - ball: {center: [0.65, 0.6], radius: 0.08}
        velocity: [-0.5, 0]
