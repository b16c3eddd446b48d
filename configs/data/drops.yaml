# Two drops of 8 cm radius colliding head-on at 1 m/s: without gravity and without walls (total momentum is
# conserved to rounding), and with gravity in the box (walls far from the collision).
name: drops
dim: 2
frames: 200
frame_dt: 0.0025
solver:
  spacing: 0.01
  sound_speed: 55
  artificial_viscosity: 0.1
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
