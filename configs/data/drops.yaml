# Two drops of 8 cm radius colliding head-on at 1 m/s: without gravity and without walls (total momentum is
# conserved to rounding), and with gravity in the box (walls far from the collision). The solver of the WBC-SPH
# recipe (wbc_sph_2d.yaml), whose test split holds the drops with gravity too.
name: drops
dim: 2
frames: 200
frame_dt: 0.0025
solver:
  spacing: 0.01
  sound_speed: 55
  artificial_viscosity: 0.1
limits:
  # The recipe's limits, for the same reason: with gravity the merged drop hits the floor at 3.4 m/s and its
  # splash runs along the floor at up to 6.7 m/s into the corners; such impacts compress (and the rebound
  # stretches) the fluid by up to U / c0 (water hammer: 6-12% here) for a few frames, at the first particles;
  # 5.03% at a corner with the default 5% limit. A stiffer fluid splashes faster: c0 = 70 m/s reaches 6.2%.
  max_density_error: 0.15
  max_mean_density_error: 0.02
scenes:
  - name: drops_no_gravity
    split: test
    walls: false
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
