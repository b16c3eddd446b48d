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
  sound_speed: 28         # 10 x sqrt(2 g 0.4 m)
  artificial_viscosity: 0.1
scenes:
  - name: dam_break
    split: test
    gravity: [0, -9.81]
    fluids:
      - box: {min: [0, 0], max: [0.2, 0.4]}
