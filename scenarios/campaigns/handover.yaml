# The paper's handover study, in the twin: 8 participants x 4 objects x 3 tries = 96 episodes of
# `vfas run` (the paper: 81.25 % grasped within 20 s of tracking start), judged twice: by the
# paper's rule and by HandoverSim's (13 s from the episode's start; any robot-human contact, a
# drop or the time limit is a failure).
name: handover
command: run
timeout_s: 1800
scenarios:
  - ../handover_bowl.yaml
  - ../handover_bottle.yaml
  - ../handover_small_box.yaml
  - ../handover_mustard.yaml
set:
  duration_s: 30.0               # room for the paper's 20 s after the tracking start
vary:
  human.participant: [p1, p2, p3, p4, p5, p6, p7, p8]
tries: 3
criteria:
  - name: paper
    success_within_s: 20.0
    from: start                  # the judge's start: the tracking start
    note: "The paper's rule: a grasp held within 20 s of the tracking start."
  - name: handoversim
    success_within_s: 13.0
    from: episode
    note: >-
      HandoverSim's limits (its episodes time out 13 s after the start); its published s0
      results for other methods, on its own scenes: Yang et al. 2021 64.58 %, Handover-Sim2Real
      68.06 %. Our success rule is stricter than its (the object held off every support, out of
      the hand, for 0.5 s).
report:
  title: "Human-to-robot handover: 8 participants x 4 objects"
  names:
    participant: human.participant
  rows: [object]
  columns: []
  paper_label: "paper (8 people)"
  paper:
    - {criterion: paper, success_rate: 0.8125}
videos: {best: 2, worst: 2}
