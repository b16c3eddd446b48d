# Hydrostatic tank: 10 cm of water at rest in the unit box; gravity ramps up over 0.1 s so that the column
# settles without a pressure wave. Validation: p(y) = rho0 |g| (H - y), |v| -> 0, surface within dx/2.
name: hydrostatic_10cm
dim: 2
frames: 400
frame_dt: 0.0025
solver:
  spacing: 0.01
  sound_speed: 55
  artificial_viscosity: 0.1
  gravity_ramp: 0.1
scenes:
  - name: hydrostatic_10cm
    split: test
    gravity: [0, -9.81]
    fluids:
      - box: {min: [0, 0], max: [1, 0.1]}
