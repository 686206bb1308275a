# Tabletop scene 04 of the static-grasping experiment (the paper: 10 scenes, 4 of the 8
# objects each, 3 tries per scene). The judge's target is the object the robot is to grasp;
# the campaign scenarios/campaigns/static.yaml runs every scene.
name: tabletop_04
seed: 4
duration_s: 30.0   # `vfas run`: proposal, tracking, servo, approach, grasp and lift take 8-20 s

robot:
  q_initial: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]   # ready pose, hand down

objects:
  - {name: mug, model: mug, pose: {xyz: [0.425, -0.141, 0.0], rpy: [0.0, 0.0, -2.903]}}
  - {name: bowl, model: bowl, pose: {xyz: [0.643, 0.142, 0.0], rpy: [0.0, 0.0, 2.010]}}
  - {name: small_box, model: small_box, pose: {xyz: [0.495, 0.009, 0.0], rpy: [0.0, 0.0, 1.527]}}
  - {name: cracker_box, model: cracker_box, pose: {xyz: [0.652, -0.090, 0.0], rpy: [0.0, 0.0, -1.347]}}

judge:
  target: mug
  timeout_s: 60.0   # the release's whole-servo budget
