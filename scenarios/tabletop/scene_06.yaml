# Tabletop scene 06 of the static-grasping experiment (the paper: 10 scenes, 4 of the 8
# objects each, 3 tries per scene). The judge's target is the object the robot is to grasp;
# the campaign scenarios/campaigns/static.yaml runs every scene.
name: tabletop_06
seed: 6
duration_s: 30.0   # `vfas run`: proposal, tracking, servo, approach, grasp and lift take 8-20 s

robot:
  q_initial: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]   # ready pose, hand down

objects:
  - {name: bottle, model: bottle, pose: {xyz: [0.503, -0.125, 0.0], rpy: [0.0, 0.0, -2.173]}}
  - {name: mustard, model: mustard, pose: {xyz: [0.676, -0.007, 0.0], rpy: [0.0, 0.0, 2.350]}}
  - {name: can, model: can, pose: {xyz: [0.573, 0.065, 0.0], rpy: [0.0, 0.0, -0.956]}}
  - {name: small_box, model: small_box, pose: {xyz: [0.655, -0.167, 0.0], rpy: [0.0, 0.0, 0.119]}}

judge:
  target: bottle
  timeout_s: 60.0   # the release's whole-servo budget
