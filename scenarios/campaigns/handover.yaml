# The paper's handover study: 8 participants x 4 objects x 3 tries = 96 episodes, success
# within 20 s of tracking start (the paper: 81.25 %).
name: handover
scenarios:
  - ../handover_bowl.yaml
  - ../handover_bottle.yaml
  - ../handover_small_box.yaml
  - ../handover_mustard.yaml
vary:
  human.participant: [p1, p2, p3, p4, p5, p6, p7, p8]
tries: 3
