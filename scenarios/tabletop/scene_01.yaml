# Tabletop scene 01 of the static-grasping experiment (the paper: 10 scenes, 4 of the 8
# objects each, 3 tries per scene). The judge's target is the object the robot is to grasp;
# the campaign scenarios/campaigns/static.yaml runs every scene.
name: tabletop_01
seed: 1
duration_s: 30.0   # `vfas run`: proposal, tracking, servo, approach, grasp and lift take 8-20 s

robot:
  q_initial: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]   # ready pose, hand down

objects:
  - {name: bowl, model: bowl, pose: {xyz: [0.581, 0.199, 0.0], rpy: [0.0, 0.0, 2.413]}}
  - {name: can, model: can, pose: {xyz: [0.651, 0.053, 0.0], rpy: [0.0, 0.0, -0.499]}}
  - {name: cracker_box, model: cracker_box, pose: {xyz: [0.401, -0.184, 0.0], rpy: [0.0, 0.0, -1.337]}}
  - {name: mug, model: mug, pose: {xyz: [0.602, -0.181, 0.0], rpy: [0.0, 0.0, 0.239]}}

judge:
  target: bowl
  timeout_s: 60.0   # the release's whole-servo budget
