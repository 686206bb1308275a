# Replanning: the goal moves from in front of a wall to behind it. A 35 cm high wall stands
# across the table; the goal (TCP pointing down, 22 cm above the table) jumps from the robot's
# side of the wall to the far side, then slides along it. The straight motion would drive the
# hand into the wall, so the GoalWrapper plans over it (RRTConnect to an IK solution of the
# goal), follows the plan, and moves the plan's end as the goal keeps moving.
name: replan_goal_behind_obstacle
seed: 4
duration_s: 9.0

obstacles:
  - {name: wall, size_m: [0.04, 0.6, 0.35], pose: {xyz: [0.5, 0.0, 0.175]}, color: [0.45, 0.55, 0.7]}

planner:
  margin_m: 0.02
  control_rate_hz: 100.0
  max_speed_mps: 0.3
  replan_time_s: 0.02

goal:
  waypoints:
    - {time_s: 0.0, pose: {xyz: [0.35, 0.0, 0.25], rpy: [3.14159265, 0.0, 0.0]}}
    - {time_s: 1.5, pose: {xyz: [0.35, 0.0, 0.25], rpy: [3.14159265, 0.0, 0.0]}}
    - {time_s: 1.6, pose: {xyz: [0.65, 0.05, 0.22], rpy: [3.14159265, 0.0, 0.0]}}
    - {time_s: 4.0, pose: {xyz: [0.65, 0.05, 0.22], rpy: [3.14159265, 0.0, 0.0]}}
    - {time_s: 6.0, pose: {xyz: [0.65, -0.15, 0.22], rpy: [3.14159265, 0.0, 0.0]}}
