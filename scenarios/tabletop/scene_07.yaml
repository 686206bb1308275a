# Tabletop scene 07 of the static-grasping experiment (the paper: 10 scenes, 4 of the 8
# objects each, 3 tries per scene). The judge's target is the object the robot is to grasp;
# the campaign scenarios/campaigns/static.yaml runs every scene.
name: tabletop_07
seed: 7
duration_s: 30.0   # `vfas run`: proposal, tracking, servo, approach, grasp and lift take 8-20 s

robot:
  q_initial: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]   # ready pose, hand down

objects:
  - {name: mug, model: mug, pose: {xyz: [0.497, -0.190, 0.0], rpy: [0.0, 0.0, 2.987]}}
  - {name: small_box, model: small_box, pose: {xyz: [0.626, 0.122, 0.0], rpy: [0.0, 0.0, -1.475]}}
  - {name: chips_can, model: chips_can, pose: {xyz: [0.521, 0.027, 0.0], rpy: [0.0, 0.0, -1.114]}}
  - {name: cracker_box, model: cracker_box, pose: {xyz: [0.664, -0.076, 0.0], rpy: [0.0, 0.0, 1.758]}}

judge:
  target: mug
  timeout_s: 60.0   # the release's whole-servo budget
