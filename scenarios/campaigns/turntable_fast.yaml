# Beyond the paper: objects faster than its 8.8 cm/s (a limitation it states: "faster objects
# need a predictor"). 4 objects at radius 10 cm, turning at 1.5 and 2.5 rad/s (15 and 25 cm/s),
# without a predictor, with a constant-velocity one and with the motion field's velocity fed
# forward, 5 tries each = 120 episodes.
# The paper has no numbers here: the table shows ours only.
name: turntable_fast
command: run
timeout_s: 1800
scenarios:
  - ../turntable_mug.yaml
  - ../turntable_can.yaml
  - ../turntable_bowl.yaml
  - ../turntable_bottle.yaml
set:
  turntable.riders[0].radius_m: 0.10
  turntable.angular_acceleration_radps2: 4.0   # reach 2.5 rad/s within 0.6 s
  turntable.goal_deg: [180.0, 360.0]           # 1.3-4.2 s of motion at these speeds (the paper's: 1.7-3.3 s)
vary:
  turntable.angular_speed_radps: [1.5, 2.5]
  tracker.predictor: [none, constant_velocity, motion_field]
tries: 5
report:
  title: "Fast objects on a turntable: no predictor vs constant velocity vs motion field"
  names:
    omega_radps: turntable.angular_speed_radps
    predictor: tracker.predictor
  rows: [object_speed_cmps, object]
  columns: [predictor]
  plot_against: object_speed_cmps
videos: {best: 2, worst: 2}
