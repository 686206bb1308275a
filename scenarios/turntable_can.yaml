# The paper's moving-object experiment: a can riding a turntable at radius 10 cm
# (ω = 2π/10 rad/s, so 6.3 cm/s), starting 0.3 s in, in a random direction, stopping at a random
# goal 60°–120° away. The robot holds still above the disc here; `vfas run` closes the loop.
# The campaign scenarios/campaigns/turntable.yaml varies the object and the radius (6, 10, 14 cm).
name: turntable_can
seed: 1
duration_s: 20.0   # as long as the judge waits (`vfas run`)

robot:
  # over the disc's centre, the wrist camera about 0.3 m above it
  q_initial: [0.0, 0.05, 0.0, -2.2, 0.0, 2.25, 0.785]

objects:
  - {name: can, model: can, pose: {xyz: [0.0, 0.0, 0.0]}}   # placed by turntable.riders

turntable:
  disc_top_center_m: [0.55, 0.0, 0.05]
  disc_radius_m: 0.2
  angular_speed_radps: 0.6283185307179586   # 2π/10
  # The paper commands the turntable when the robot is at the pre-grasp; ours starts as the
  # robot sets off for it (it arrives about 1 s in), so that the object is already moving when
  # the robot gets there and the robot tracks it to its stop (grasp.still_max_speed_mps).
  start_time_s: 0.3
  direction: random
  goal_deg: [60.0, 120.0]
  riders:
    - {object: can, radius_m: 0.10, azimuth_deg: 180.0}

judge:
  target: can
  timeout_s: 20.0

grasp:
  # As in the handovers: the paper's 0.85 was set on its network's scores; at the pre-grasp of
  # a moving object ours hover about 0.8, so five in a row above 0.85 kept the arm waiting
  # there until the episode timed out (the turntable campaign, fixed latency: 13 of 36
  # grasped with 0.6, 11 with 0.85).
  reached_min_score: 0.6
  # The paper's protocol: track the moving object from the pre-grasp and grasp it once it has
  # stopped (a 0.5 s window in which the tracked grasp moved less than 5 mm).
  still_max_speed_mps: 0.01
