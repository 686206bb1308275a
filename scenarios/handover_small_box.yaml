# Human-to-robot handover of the small_box (the paper's study: 8 participants x 4 objects x 3 tries).
# A participant carries the small_box in, presents it in front of the waiting gripper, moves and turns
# it while waiting, and lets go once both fingers hold it (HandoverSim's rule). Here the robot
# holds still; `vfas run` closes the loop. The campaign scenarios/campaigns/handover.yaml varies
# the participant, the object and the seed.
name: handover_small_box
seed: 1
duration_s: 12.0

robot:
  # waiting pose: the gripper tilted 45 degrees down towards the person, TCP 0.4 m above the table
  q_initial: [0.0, -0.65, 0.0, -2.82, 0.0, 2.96, 0.785]

objects:
  - {name: small_box, model: small_box}   # starts in the participant's hand

human:
  participant: p1
  object: small_box
  toward_human: [1.0, 0.0, 0.0]   # the person stands in front of the robot, across the table

judge:
  target: small_box
  timeout_s: 20.0                 # the paper: a grasp within 20 s of tracking start

grasp:
  # The paper's 0.85 for "tracked at the pre-grasp" was set on its network's scores; ours scatter
  # over 0.5-0.9 from frame to frame at a good pre-grasp, so five in a row above 0.85 rarely
  # happen (demo_handover.yaml keeps the same 0.6).
  reached_min_score: 0.6
