# The paper's moving-object experiment: 4 objects x 3 radii (3.8, 6.3, 8.8 cm/s at ω = 2π/10)
# x 5 tries = 60 episodes (the paper, adaptive sampling on: 90 / 85 / 80 % at 6 / 10 / 14 cm).
name: turntable
scenarios:
  - ../turntable_mug.yaml
  - ../turntable_can.yaml
  - ../turntable_bowl.yaml
  - ../turntable_bottle.yaml
vary:
  turntable.riders[0].radius_m: [0.06, 0.10, 0.14]
tries: 5
