# Dam break (Koshizuka & Oka 1996 setup): a column of width a = 0.2 m and height 2a at the left wall of a
# 1.2 m wide tank, g = 9.81, 2.5 ms frames. Z = x_front / a against T = t sqrt(2 g / a) is compared with the
# experiment in sph.md 3; T = 2.5 is t = 0.25 s (frame 101).
name: dam_break_2d
dim: 2
frames: 240
frame_dt: 0.0025
domain: [[0, 1.2], [0, 0.6]]
solver:
  spacing: 0.01
  # c0 >= 10 x the fastest flow (Mach <= 0.1): the run-up at the far wall reaches 3.3 m/s, so c0 = 28 (10 x
  # the 2.8 m/s of a fall from the column's top) gives Mach 0.12 there and density errors of up to 6.9% at
  # the impact (the 5% limit failed). 55 m/s, the recipe's, keeps them within 1.7% at the same 64 substeps per
  # frame, and the front nearer the experiment.
  sound_speed: 55
  artificial_viscosity: 0.1
scenes:
  - name: dam_break
    split: test
    gravity: [0, -9.81]
    fluids:
      - box: {min: [0, 0], max: [0.2, 0.4]}
