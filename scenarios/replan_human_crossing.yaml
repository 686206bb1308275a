# Replanning: a human arm crosses between the gripper and the object it is servoing to.
# The goal is the pre-grasp 12 cm above a can on the table, reached from the ready pose along
# a diagonal. Before the robot sets off, a person's hand and arm sweep in from the right and
# stop across that diagonal, 36 cm above the table; they withdraw after two seconds. The
# GoalWrapper sees the straight way blocked, plans around the hand (with 4 cm of margin to the
# human), slows near it, and would stop rather than touch it.
# `vfas plan scenarios/replan_human_crossing.yaml --video out.mp4 --json out.json`
name: replan_human_crossing
seed: 3
duration_s: 7.0

objects:
  - {name: can, model: can, pose: {xyz: [0.55, 0.0, 0.0]}}

planner:
  margin_m: 0.02
  human_margin_m: 0.04
  control_rate_hz: 100.0
  max_speed_mps: 0.25
  replan_time_s: 0.02

goal:
  target: can
  waypoints:
    # TCP pointing down (rpy [pi, 0, 0]): the ready pose until 1 s, then 12 cm above the can
    - {time_s: 0.0, pose: {xyz: [0.307, 0.0, 0.487], rpy: [3.14159265, 0.0, 0.0]}}
    - {time_s: 1.0, pose: {xyz: [0.307, 0.0, 0.487], rpy: [3.14159265, 0.0, 0.0]}}
    - {time_s: 1.1, pose: {xyz: [0.55, 0.0, 0.222], rpy: [3.14159265, 0.0, 0.0]}}

# The hand's frame: x from the wrist to the finger tips, z out of the palm.
human_arm:
  shoulder_m: [0.75, -0.75, 0.45]
  waypoints:
    - {time_s: 0.0, pose: {xyz: [0.45, -0.55, 0.36], rpy: [3.14159265, 0.0, 1.5708]}}
    - {time_s: 0.8, pose: {xyz: [0.42, -0.06, 0.36], rpy: [3.14159265, 0.0, 1.5708]}}
    - {time_s: 3.0, pose: {xyz: [0.42, -0.06, 0.36], rpy: [3.14159265, 0.0, 1.5708]}}
    - {time_s: 4.0, pose: {xyz: [0.45, -0.60, 0.36], rpy: [3.14159265, 0.0, 1.5708]}}
