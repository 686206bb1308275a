# The default closed-loop demo (`make demo`, `vfas run scenarios/demo_handover.yaml`): study
# participant p1 carries a bottle in and presents it in front of the waiting gripper; the wrist
# camera's frames go through the VFAS tracker (geometric evaluator), the grasp state machine and
# the planner's goal wrapper to the robot, which takes the bottle from the hand; the judge decides
# from physics (success: the bottle held between both fingers, out of the hand, for 0.5 s).
#
# The tracker's result applies after its measured compute time (`--latency fixed:50ms` for a
# reproducible run). docs/scenario.md describes every section.
name: demo_handover
# One handover among many (the handover campaign's success rate is 36.5 %): this seed's person,
# noise and sampling succeed with both evaluators under `--latency fixed:50ms`, which the tests
# check; seed 1 ends in a drop since the fingers got pads (the bottle slips out while closing).
seed: 4
duration_s: 20.0

robot:
  # waiting pose: the gripper tilted 45 degrees down towards the person, TCP 0.4 m above the table
  q_initial: [0.0, -0.65, 0.0, -2.82, 0.0, 2.96, 0.785]

objects:
  - {name: bottle, model: bottle}   # starts in the participant's hand

human:
  participant: p1
  object: bottle
  toward_human: [1.0, 0.0, 0.0]   # the person stands in front of the robot, across the table

judge:
  target: bottle
  timeout_s: 20.0                 # the paper: a grasp within 20 s of tracking start

method: vfas
latency: measured

tracker:
  evaluator: learned              # the shipped network (assets/models/); `geometric` needs no weights

grasp:
  mode: handover
  # The paper's 0.85 for "tracked at the pre-grasp" was set on its network's scores; ours (and
  # the geometric evaluator's) best score at a good pre-grasp scatters over 0.5-0.9 from frame to
  # frame (depth noise, grazing holes), so five in a row above 0.85 rarely happen. 0.6 keeps the
  # rule's intent (a confident grasp, tracked within 2.5 cm and 5 degrees for five iterations).
  reached_min_score: 0.6
