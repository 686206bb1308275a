# Tabletop scene 09 of the static-grasping experiment (the paper: 10 scenes, 4 of the 8
# objects each, 3 tries per scene). The judge's target is the object the robot is to grasp;
# the campaign scenarios/campaigns/static.yaml runs every scene.
name: tabletop_09
seed: 9
duration_s: 30.0   # `vfas run`: proposal, tracking, servo, approach, grasp and lift take 8-20 s

robot:
  q_initial: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]   # ready pose, hand down

objects:
  - {name: mug, model: mug, pose: {xyz: [0.570, -0.108, 0.0], rpy: [0.0, 0.0, 2.408]}}
  - {name: can, model: can, pose: {xyz: [0.477, 0.151, 0.0], rpy: [0.0, 0.0, -0.629]}}
  - {name: mustard, model: mustard, pose: {xyz: [0.602, 0.071, 0.0], rpy: [0.0, 0.0, 1.144]}}
  - {name: small_box, model: small_box, pose: {xyz: [0.430, 0.048, 0.0], rpy: [0.0, 0.0, -1.792]}}

judge:
  target: mug
  timeout_s: 60.0   # the release's whole-servo budget
