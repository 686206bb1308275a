# Tabletop scene 08 of the static-grasping experiment (the paper: 10 scenes, 4 of the 8
# objects each, 3 tries per scene). The judge's target is the object the robot is to grasp;
# the campaign scenarios/campaigns/static.yaml runs every scene.
name: tabletop_08
seed: 8
duration_s: 30.0   # `vfas run`: proposal, tracking, servo, approach, grasp and lift take 8-20 s

robot:
  q_initial: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]   # ready pose, hand down

objects:
  - {name: small_box, model: small_box, pose: {xyz: [0.576, -0.185, 0.0], rpy: [0.0, 0.0, 1.209]}}
  - {name: cracker_box, model: cracker_box, pose: {xyz: [0.427, -0.075, 0.0], rpy: [0.0, 0.0, -1.763]}}
  - {name: can, model: can, pose: {xyz: [0.530, 0.047, 0.0], rpy: [0.0, 0.0, -2.069]}}
  - {name: mustard, model: mustard, pose: {xyz: [0.677, 0.215, 0.0], rpy: [0.0, 0.0, 2.579]}}

judge:
  target: small_box
  timeout_s: 60.0   # the release's whole-servo budget
