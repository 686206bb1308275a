# Tabletop scene 05 of the static-grasping experiment (the paper: 10 scenes, 4 of the 8
# objects each, 3 tries per scene). The judge's target is the object the robot is to grasp;
# the campaign scenarios/campaigns/static.yaml runs every scene.
name: tabletop_05
seed: 5
duration_s: 30.0   # `vfas run`: proposal, tracking, servo, approach, grasp and lift take 8-20 s

robot:
  q_initial: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]   # ready pose, hand down

objects:
  - {name: can, model: can, pose: {xyz: [0.637, 0.065, 0.0], rpy: [0.0, 0.0, 2.760]}}
  - {name: chips_can, model: chips_can, pose: {xyz: [0.500, 0.120, 0.0], rpy: [0.0, 0.0, 1.737]}}
  - {name: bowl, model: bowl, pose: {xyz: [0.602, -0.207, 0.0], rpy: [0.0, 0.0, -1.164]}}
  - {name: bottle, model: bottle, pose: {xyz: [0.441, -0.207, 0.0], rpy: [0.0, 0.0, -2.408]}}

judge:
  target: can
  timeout_s: 60.0   # the release's whole-servo budget
