# Replanning: a goal near the joint limits. The goal jumps from in front of the robot to behind
# it, on its left (160 degrees round from the front): the straight Cartesian motion would sweep
# the hand through the robot's own column, so the GoalWrapper plans in joint space to an IK
# solution that turns joint 1 to within a few degrees of its limit (2.8973 rad), the solutions
# ranked by their distance from the limits, and comes back the same way.
name: replan_joint_limits
seed: 5
duration_s: 10.0

planner:
  margin_m: 0.02
  control_rate_hz: 100.0
  max_speed_mps: 0.6
  replan_time_s: 0.02

goal:
  waypoints:
    - {time_s: 0.0, pose: {xyz: [0.45, 0.0, 0.3], rpy: [3.14159265, 0.0, 0.0]}}
    - {time_s: 1.4, pose: {xyz: [0.45, 0.0, 0.3], rpy: [3.14159265, 0.0, 0.0]}}
    - {time_s: 1.5, pose: {xyz: [-0.45, 0.16, 0.3], rpy: [3.14159265, 0.0, 2.8]}}
    - {time_s: 5.5, pose: {xyz: [-0.45, 0.16, 0.3], rpy: [3.14159265, 0.0, 2.8]}}
    - {time_s: 5.6, pose: {xyz: [0.45, 0.0, 0.3], rpy: [3.14159265, 0.0, 0.0]}}
