# Tabletop scene 02 of the static-grasping experiment (the paper: 10 scenes, 4 of the 8
# objects each, 3 tries per scene). The judge's target is the object the robot is to grasp;
# the campaign scenarios/campaigns/static.yaml runs every scene.
name: tabletop_02
seed: 2
duration_s: 30.0   # `vfas run`: proposal, tracking, servo, approach, grasp and lift take 8-20 s

robot:
  q_initial: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]   # ready pose, hand down

objects:
  - {name: cracker_box, model: cracker_box, pose: {xyz: [0.487, 0.153, 0.0], rpy: [0.0, 0.0, -0.824]}}
  - {name: chips_can, model: chips_can, pose: {xyz: [0.529, -0.180, 0.0], rpy: [0.0, 0.0, 2.457]}}
  - {name: bowl, model: bowl, pose: {xyz: [0.675, 0.006, 0.0], rpy: [0.0, 0.0, 1.917]}}
  - {name: small_box, model: small_box, pose: {xyz: [0.481, -0.019, 0.0], rpy: [0.0, 0.0, 1.960]}}

judge:
  target: cracker_box
  timeout_s: 60.0   # the release's whole-servo budget
