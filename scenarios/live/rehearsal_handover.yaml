# A rehearsal of the hardware loop on the twin (`backend: live` with the twin as the plant): the
# demo's handover (participant p1 presents a bottle), run through exactly the loop `vfas run`
# runs on a RealSense and a Panda (app/live_runner.h) — the mirror twin following the measured
# joints, the safety filter and the watchdog in front of every command — with the twin's wrist
# camera and robot behind the same ports and its physics as the clock. Switch to the robot by
# changing `live` alone (docs/hardware.md):
#
#   live: {camera: realsense, robot: franka, robot_ip: 172.16.0.2, dry_run: true}
#
# The planner knows only the table and the obstacles here, as on the robot (nothing senses the
# human); the plant's judge still reports what happened.
name: rehearsal_handover
seed: 1
duration_s: 15.0

robot:
  q_initial: [0.0, -0.65, 0.0, -2.82, 0.0, 2.96, 0.785]

objects:
  - {name: bottle, model: bottle}

human:
  participant: p1
  object: bottle
  toward_human: [1.0, 0.0, 0.0]

judge:
  target: bottle
  timeout_s: 20.0

method: vfas
latency: fixed:50ms   # the plant's clock is simulated: a fixed latency makes the run reproducible

tracker:
  evaluator: learned

grasp:
  mode: handover
  reached_min_score: 0.6

backend: live
live:
  camera: twin
  robot: twin
  dry_run: false      # the plant's arm moves; on the robot, start with true
