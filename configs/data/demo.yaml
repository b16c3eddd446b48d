# The demo data set (scripts/demo.sh): dam breaks, the classic first test of a particle fluid solver, in a
# 1 m x 0.5 m tank at the WBC-SPH spacing (0.01 m): columns of fluid at rest collapse under gravity, run along
# the floor, climb the far wall and slosh back, some around an obstacle. 300 frames of 2.5 ms (0.75 s); 6/1/1
# scenes of 700-1,000 fluid particles; generated in 89 s here. Why not the WBC-SPH recipe's random drops: a short
# training (minutes, not the paper's 50k iterations) learns to hold fluid up against gravity and to turn it
# at walls, but not to stop blocks that hit a wall at 4 m/s (tried: the fluid left the box).
# `dmcf generate --config configs/data/demo.yaml --out data/demo`
name: demo
dim: 2
frames: 300
frame_dt: 0.0025
domain: [[0, 1], [0, 0.5]]
solver:
  spacing: 0.01
  sound_speed: 28         # 10 x sqrt(2 g 0.4 m), the tallest column
  artificial_viscosity: 0.1
limits:
  max_density_error: 0.15
  max_mean_density_error: 0.02
  max_mach: 0.3
  energy_rise: 0.05
scenes:
  - name: column_left
    split: train
    gravity: [0, -9.81]
    fluids:
      - box: {min: [0, 0], max: [0.25, 0.4]}
  - name: column_right_low
    split: train
    gravity: [0, -9.81]
    fluids:
      - box: {min: [0.65, 0], max: [1, 0.25]}
  - name: column_left_ball
    split: train
    gravity: [0, -9.81]
    fluids:
      - box: {min: [0, 0], max: [0.2, 0.35]}
    obstacles:
      - ball: {center: [0.6, 0.07], radius: 0.07}
  - name: two_columns
    split: train
    gravity: [0, -9.81]
    fluids:
      - box: {min: [0, 0], max: [0.15, 0.3]}
      - box: {min: [0.82, 0], max: [1, 0.25]}
  - name: drop_into_pool
    split: train
    gravity: [0, -9.81]
    fluids:
      - box: {min: [0, 0], max: [1, 0.07]}
      - ball: {center: [0.4, 0.3], radius: 0.08}
  - name: column_middle_block
    split: train
    gravity: [0, -9.81]
    fluids:
      - box: {min: [0.35, 0], max: [0.6, 0.3]}
    obstacles:
      - box: {min: [0.8, 0], max: [0.9, 0.12]}
  - name: column_right_ball
    split: valid
    gravity: [0, -9.81]
    fluids:
      - box: {min: [0.75, 0], max: [1, 0.35]}
    obstacles:
      - ball: {center: [0.35, 0.06], radius: 0.06}
  - name: dam_break_block
    split: test
    gravity: [0, -9.81]
    fluids:
      - box: {min: [0, 0], max: [0.3, 0.3]}
    obstacles:
      - box: {min: [0.6, 0], max: [0.7, 0.1]}
