# The default demo of `vfas sim`: a Panda at the world origin on the edge of a table, four
# catalogue objects in front of it, and a scripted 8 s joint trajectory that sweeps the hand
# over them, closes and reopens the gripper once, and returns to the ready pose.
#
# Also an example of every section; docs/scenario.md is the reference (every key, its type,
# default, unit and range). Every key is optional unless the reference says otherwise; a key
# left out takes its default. Units: metres, seconds, radians unless a key's suffix says
# otherwise (_deg, _kg, ...).

name: default          # default: the file's stem
seed: 7                # every random choice (sensor noise, ...) derives from it
duration_s: 9.0        # simulated seconds: the trajectory (8 s) and 1 s to settle

physics:
  time_step_s: 0.001   # 1 kHz, the Panda's control rate
  gravity_mps2: [0.0, 0.0, -9.81]
  solver_iterations: 30

robot:
  # urdf: assets/panda/panda.urdf   # default; relative paths: the YAML's directory, then the source tree
  base_pose: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}   # T_world_base; rpy: R = Rz(y) Ry(p) Rx(r)
  # The ready pose: hand pointing down, TCP about 0.49 m above the table.
  q_initial: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
  gripper_width_initial_m: 0.08                     # fully open
  finger_joints: [panda_finger_joint1, panda_finger_joint2]
  acceleration_limits: [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]   # rad/s^2, one per arm joint

# A 1.0 x 1.2 m table whose top (z = 0) reaches from x = 0.05 to 1.05 m in front of the robot.
table:
  enabled: true
  size_m: [1.0, 1.2, 0.05]       # x, y, thickness
  top_center_m: [0.55, 0.0, 0.0]
  friction: 0.6
  color: [0.55, 0.42, 0.30]      # rgb or rgba, each in [0, 1]

# Free objects. Each has a unique name and exactly one of `model` (a catalogue model: bowl,
# bottle, can, chips_can, cracker_box, mug, mustard, small_box) or `mesh` (an OBJ/STL file).
# Catalogue objects have their frame at the centre of their bottom face, z up: z = 0 stands
# them on the table. mass_kg, friction and color override the model's own.
objects:
  - {name: mug, model: mug, pose: {xyz: [0.45, 0.15, 0.0], rpy: [0.0, 0.0, 1.57]}}
  - {name: can, model: can, pose: {xyz: [0.52, -0.02, 0.0]}}
  - name: cracker_box
    model: cracker_box
    pose: {xyz: [0.62, -0.17, 0.0], rpy: [0.0, 0.0, 0.3]}
  - name: bowl
    model: bowl
    color: [0.85, 0.85, 0.80]
    pose: {xyz: [0.63, 0.10, 0.0]}
  # A mesh object (scale turns the file's units into metres; collision lists convex parts,
  # and without it the mesh is decomposed automatically):
  # - name: scan
  #   mesh: assets/objects/scan.obj
  #   scale: 0.001
  #   collision: [assets/objects/scan_parts.obj]
  #   mass_kg: 0.3
  #   friction: 0.7
  #   color: [1.0, 0.0, 0.0, 1.0]
  #   pose: {xyz: [0.5, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}

# The wrist camera, modelled on an Intel RealSense D405 (the values are the defaults).
wrist_camera:
  width: 640
  height: 480
  hfov_deg: 87.0
  vfov_deg: 58.0
  min_range_m: 0.07              # nearer: no depth
  max_range_m: 0.5               # farther: no depth
  fps: 30.0
  frame: camera_optical_frame    # URDF link of the optical frame (z forward, x right, y down)
  noise: true                    # false: ideal depth
  depth_noise_base_m: 0.0002     # sigma(z) = base + quadratic * z^2
  depth_noise_quadratic_per_m: 0.004
  grazing_angle_deg: 80.0        # surfaces seen more obliquely than this lose depth ...
  grazing_dropout: 0.7           # ... with this probability per pixel

# A fixed third-person camera for --video and --frames.
view_camera:
  width: 640
  height: 480
  hfov_deg: 60.0
  eye_m: [1.6, -1.1, 0.9]
  target_m: [0.45, 0.0, 0.15]
  up: [0.0, 0.0, 1.0]

render:
  platform: auto                 # auto, surfaceless (CPU, Mesa llvmpipe) or device (GPU)
  device_index: 0                # which EGL device, for platform: device

# Joint-space script: waypoint times strictly increase; q has one position per joint of
# robot.q_initial; positions are interpolated with minimum jerk between waypoints. A
# waypoint's gripper_width_m is commanded at its time and held until the next one.
# The joint 6 angle tracks q2 - q4 so that the hand keeps pointing down.
trajectory:
  - {time_s: 0.0, q: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785], gripper_width_m: 0.08}
  # left, over the mug: TCP about 0.29 m above the table, hand turned by +0.5 rad
  - {time_s: 1.5, q: [0.45, -0.2, 0.0, -2.4, 0.0, 2.2, 1.285]}
  # straight ahead, over the can: TCP about 0.26 m; close the gripper
  - {time_s: 3.0, q: [0.0, 0.05, 0.0, -2.2, 0.0, 2.25, 0.785], gripper_width_m: 0.0}
  # right, beside the cracker box: TCP about 0.26 m, hand turned by -0.6 rad
  - {time_s: 4.5, q: [-0.45, 0.0, 0.0, -2.25, 0.0, 2.25, 0.185]}
  # back towards the centre and up a little; open the gripper
  - {time_s: 6.0, q: [-0.1, -0.3, 0.0, -2.5, 0.0, 2.2, 0.785], gripper_width_m: 0.08}
  # home
  - {time_s: 8.0, q: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]}

output:
  video_fps: 30.0
