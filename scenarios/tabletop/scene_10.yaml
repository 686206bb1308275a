# Tabletop scene 10 of the static-grasping experiment (the paper: 10 scenes, 4 of the 8
# objects each, 3 tries per scene). The judge's target is the object the robot is to grasp;
# the campaign scenarios/campaigns/static.yaml runs every scene.
name: tabletop_10
seed: 10
duration_s: 30.0   # `vfas run`: proposal, tracking, servo, approach, grasp and lift take 8-20 s

robot:
  q_initial: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]   # ready pose, hand down

objects:
  - {name: small_box, model: small_box, pose: {xyz: [0.542, 0.012, 0.0], rpy: [0.0, 0.0, 0.086]}}
  - {name: bowl, model: bowl, pose: {xyz: [0.491, 0.219, 0.0], rpy: [0.0, 0.0, -0.679]}}
  - {name: mustard, model: mustard, pose: {xyz: [0.674, 0.101, 0.0], rpy: [0.0, 0.0, -2.317]}}
  - {name: chips_can, model: chips_can, pose: {xyz: [0.417, 0.073, 0.0], rpy: [0.0, 0.0, -2.925]}}

judge:
  target: small_box
  timeout_s: 60.0   # the release's whole-servo budget
