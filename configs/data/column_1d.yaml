# 1D liquid columns for the paper's Table 1 experiment: columns of 1-40 particles (radius 0.005) resting on two
# boundary particles, and free fall of 1-5 particles from 1 cm above them; 2.5 ms frames, 100 frames.
name: column_1d
dim: 1
frames: 100
frame_dt: 0.0025
domain: [[0, 0.5]]
solver:
  spacing: 0.01
  sound_speed: 55
  artificial_viscosity: 0.1
  wall_layers: 2
scenes:
  - {name: column_01, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.01]}}]}
  - {name: column_02, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.02]}}]}
  - {name: column_03, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.03]}}]}
  - {name: column_04, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.04]}}]}
  - {name: column_05, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.05]}}]}
  - {name: column_06, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.06]}}]}
  - {name: column_07, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.07]}}]}
  - {name: column_08, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.08]}}]}
  - {name: column_09, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.09]}}]}
  - {name: column_10, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.1]}}]}
  - {name: column_11, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.11]}}]}
  - {name: column_12, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.12]}}]}
  - {name: column_13, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.13]}}]}
  - {name: column_14, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.14]}}]}
  - {name: column_15, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.15]}}]}
  - {name: column_16, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.16]}}]}
  - {name: column_17, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.17]}}]}
  - {name: column_18, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.18]}}]}
  - {name: column_19, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.19]}}]}
  - {name: column_20, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.2]}}]}
  - {name: column_21, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.21]}}]}
  - {name: column_22, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.22]}}]}
  - {name: column_23, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.23]}}]}
  - {name: column_24, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.24]}}]}
  - {name: column_25, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.25]}}]}
  - {name: column_26, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.26]}}]}
  - {name: column_27, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.27]}}]}
  - {name: column_28, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.28]}}]}
  - {name: column_29, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.29]}}]}
  - {name: column_30, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.3]}}]}
  - {name: column_31, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.31]}}]}
  - {name: column_32, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.32]}}]}
  - {name: column_33, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.33]}}]}
  - {name: column_34, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.34]}}]}
  - {name: column_35, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.35]}}]}
  - {name: column_36, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.36]}}]}
  - {name: column_37, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.37]}}]}
  - {name: column_38, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.38]}}]}
  - {name: column_39, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.39]}}]}
  - {name: column_40, split: train, gravity: [-9.81], fluids: [{box: {min: [0], max: [0.4]}}]}
  - {name: fall_1, split: test, gravity: [-9.81], fluids: [{box: {min: [0.01], max: [0.02]}}]}
  - {name: fall_2, split: test, gravity: [-9.81], fluids: [{box: {min: [0.01], max: [0.03]}}]}
  - {name: fall_3, split: test, gravity: [-9.81], fluids: [{box: {min: [0.01], max: [0.04]}}]}
  - {name: fall_4, split: test, gravity: [-9.81], fluids: [{box: {min: [0.01], max: [0.05]}}]}
  - {name: fall_5, split: test, gravity: [-9.81], fluids: [{box: {min: [0.01], max: [0.06]}}]}
