# The paper's moving-object experiment, in the twin: 4 objects x 3 radii (6, 10, 14 cm at
# ω = 2π/10 rad/s: 3.8, 6.3, 8.8 cm/s) x adaptive sampling off/on x 5 tries = 120 episodes of
# `vfas run` (the paper, real Panda: off 95 / 60 / 35 %, on 90 / 85 / 80 %).
name: turntable
command: run
timeout_s: 1800
scenarios:
  - ../turntable_mug.yaml
  - ../turntable_can.yaml
  - ../turntable_bowl.yaml
  - ../turntable_bottle.yaml
vary:
  turntable.riders[0].radius_m: [0.06, 0.10, 0.14]
  tracker.adaptive_sampling: [false, true]
# The paper's "without adaptive sampling": "the motion vector field estimator and the dynamic
# sampling region resizing are disabled", so the seed shift goes with the resizing.
tie:
  tracker.motion_compensation: tracker.adaptive_sampling
tries: 5
report:
  title: "Moving objects on a turntable: adaptive sampling off vs on"
  names:
    radius_m: turntable.riders[0].radius_m
    adaptive_sampling: tracker.adaptive_sampling
  rows: [radius_m, object_speed_cmps]
  columns: [adaptive_sampling]
  paper_label: "paper (real Panda)"
  paper:
    - {radius_m: 0.06, adaptive_sampling: false, success_rate: 0.95}
    - {radius_m: 0.10, adaptive_sampling: false, success_rate: 0.60}
    - {radius_m: 0.14, adaptive_sampling: false, success_rate: 0.35}
    - {radius_m: 0.06, adaptive_sampling: true, success_rate: 0.90}
    - {radius_m: 0.10, adaptive_sampling: true, success_rate: 0.85}
    - {radius_m: 0.14, adaptive_sampling: true, success_rate: 0.80}
  plot_against: object_speed_cmps
videos: {best: 2, worst: 2}
