# Replanning: a target on a shelf. A shelf stands on the table in front of the robot, its
# compartment 14 to 38 cm above the table; a small box sits on its lower board. The robot starts
# with its hand above the shelf. The goal is a horizontal pre-grasp in front of the
# compartment, then the grasp inside it, where the box may enter between the fingers
# (target_contact). The straight way from above the shelf to the pre-grasp runs into the
# shelf's top; the GoalWrapper plans around its front edge, then servos into the compartment.
name: replan_shelf
seed: 6
duration_s: 10.0

robot:
  # TCP 62 cm above the table over the shelf, pointing down
  q_initial: [0.0, 0.122, 0.0, -1.144, 0.0, 1.266, 0.785]

objects:
  - {name: box, model: small_box, pose: {xyz: [0.59, 0.0, 0.14]}}

obstacles:
  - {name: bottom_board, size_m: [0.30, 0.60, 0.02], pose: {xyz: [0.65, 0.0, 0.13]}, color: [0.6, 0.45, 0.3]}
  - {name: middle_board, size_m: [0.30, 0.60, 0.02], pose: {xyz: [0.65, 0.0, 0.39]}, color: [0.6, 0.45, 0.3]}
  - {name: top_board, size_m: [0.30, 0.60, 0.02], pose: {xyz: [0.65, 0.0, 0.52]}, color: [0.6, 0.45, 0.3]}
  - {name: left_side, size_m: [0.30, 0.02, 0.53], pose: {xyz: [0.65, 0.31, 0.265]}, color: [0.6, 0.45, 0.3]}
  - {name: right_side, size_m: [0.30, 0.02, 0.53], pose: {xyz: [0.65, -0.31, 0.265]}, color: [0.6, 0.45, 0.3]}
  - {name: back, size_m: [0.02, 0.64, 0.53], pose: {xyz: [0.81, 0.0, 0.265]}, color: [0.6, 0.45, 0.3]}

planner:
  margin_m: 0.015
  control_rate_hz: 100.0
  max_speed_mps: 0.5
  replan_time_s: 0.02

goal:
  target: box
  waypoints:
    # TCP pointing along +x (rpy [0, pi/2, 0]), closing axis horizontal
    - {time_s: 0.0, pose: {xyz: [0.42, 0.0, 0.2], rpy: [0.0, 1.5708, 0.0]}}
    - {time_s: 5.0, pose: {xyz: [0.42, 0.0, 0.2], rpy: [0.0, 1.5708, 0.0]}}
    - {time_s: 6.0, pose: {xyz: [0.57, 0.0, 0.2], rpy: [0.0, 1.5708, 0.0]}, target_contact: true}
