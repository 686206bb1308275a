<?xml version="1.0"?>
<!--
  The Franka Hand with its wrist Intel RealSense D405, alone: the hand-only model the grasp
  labeller (twin/grasp_labeler.h) floats around an object, and the dataset generator renders the
  wrist camera from (ACRONYM-style labelling needs the hand without the arm).

  Every link, joint, visual, collision and inertial element below is a verbatim copy of the
  "Franka Hand" and "wrist camera" sections of panda.urdf; the only difference is that
  panda_hand is the root (its fixed joint to the flange, panda_link8, is left out), so this
  model's base frame is the hand frame. tests/twin/grasp_labeler_test.cc checks that the two
  files agree element for element. See panda.urdf for the sources and frame conventions.
-->
<robot name="panda_hand">
  <material name="panda_white"><color rgba="0.95 0.95 0.95 1"/></material>
  <material name="panda_grey"><color rgba="0.6 0.6 0.62 1"/></material>
  <material name="panda_dark_grey"><color rgba="0.22 0.22 0.24 1"/></material>
  <material name="panda_black"><color rgba="0.05 0.05 0.05 1"/></material>


  <!-- ===== Franka Hand ===== -->
  <link name="panda_hand">
    <visual name="flange_adapter">
      <origin xyz="0 0 0.0042" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.0084"/></geometry>
      <material name="panda_dark_grey"/>
    </visual>
    <visual name="body">
      <origin xyz="0 0 0.0334" rpy="0 0 0"/>
      <geometry><box size="0.065 0.13 0.05"/></geometry>
      <material name="panda_dark_grey"/>
    </visual>
    <visual name="body_end0">
      <origin xyz="0 -0.065 0.0334" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.065"/></geometry>
      <material name="panda_dark_grey"/>
    </visual>
    <visual name="body_end1">
      <origin xyz="0 0.065 0.0334" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.065"/></geometry>
      <material name="panda_dark_grey"/>
    </visual>
    <visual name="camera_bracket">
      <origin xyz="-0.039 0 0.0225" rpy="0 0 0"/>
      <geometry><box size="0.0135 0.03 0.025"/></geometry>
      <material name="panda_grey"/>
    </visual>
    <!-- The hand's housing as it is, ending where the fingers come out (z = 0.0584), so an
         object can sit between the fingers. FACTS.md's two hand capsules are a planning model:
         the second one wraps the whole finger region, and the first reaches 2.2 cm past the
         finger base; a physics shape must not fill the space a grasped object occupies. -->
    <collision name="housing">
      <origin xyz="0 0 0.0334" rpy="0 0 0"/>
      <geometry><box size="0.065 0.18 0.05"/></geometry>
    </collision>
    <collision name="flange_adapter">
      <origin xyz="0 0 0.0042" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.0084"/></geometry>
    </collision>
    <inertial>
      <origin xyz="-0.01 0 0.03" rpy="0 0 0"/>
      <mass value="0.73"/>
      <inertia ixx="0.001765" ixy="0" ixz="0" iyy="0.0005434" iyz="0" izz="0.001765"/>
    </inertial>
  </link>
  <link name="panda_leftfinger">
    <visual name="finger_base">
      <origin xyz="0 0.005 0.015" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.03"/></geometry>
      <material name="panda_dark_grey"/>
    </visual>
    <visual name="finger_tip">
      <origin xyz="0 0.006 0.04" rpy="0 0 0"/>
      <geometry><box size="0.02 0.008 0.02"/></geometry>
      <material name="panda_dark_grey"/>
    </visual>
    <visual name="finger_pad">
      <origin xyz="0 0.001 0.04" rpy="0 0 0"/>
      <geometry><box size="0.02 0.002 0.02"/></geometry>
      <material name="panda_black"/>
    </visual>
    <collision name="finger_box">
      <origin xyz="0 0.005 0.025" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.05"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0.005 0.025" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="3.25e-06" ixy="0" ixz="0" iyy="3.625e-06" iyz="0" izz="6.25e-07"/>
    </inertial>
  </link>
  <joint name="panda_finger_joint1" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_leftfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" velocity="0.2" effort="70"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>
  <link name="panda_rightfinger">
    <visual name="finger_base">
      <origin xyz="0 -0.005 0.015" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.03"/></geometry>
      <material name="panda_dark_grey"/>
    </visual>
    <visual name="finger_tip">
      <origin xyz="0 -0.006 0.04" rpy="0 0 0"/>
      <geometry><box size="0.02 0.008 0.02"/></geometry>
      <material name="panda_dark_grey"/>
    </visual>
    <visual name="finger_pad">
      <origin xyz="0 -0.001 0.04" rpy="0 0 0"/>
      <geometry><box size="0.02 0.002 0.02"/></geometry>
      <material name="panda_black"/>
    </visual>
    <collision name="finger_box">
      <origin xyz="0 -0.005 0.025" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.05"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 -0.005 0.025" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="3.25e-06" ixy="0" ixz="0" iyy="3.625e-06" iyz="0" izz="6.25e-07"/>
    </inertial>
  </link>
  <joint name="panda_finger_joint2" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_rightfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" velocity="0.2" effort="70"/>
    <dynamics damping="0.1" friction="0"/>
    <mimic joint="panda_finger_joint1" multiplier="1" offset="0"/>
  </joint>
  <link name="panda_hand_tcp"/>
  <joint name="panda_hand_tcp_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_hand_tcp"/>
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
  </joint>

  <!-- ===== wrist camera: Intel RealSense D405 (42 x 42 x 23 mm) =====
    camera_link: centre of the camera body, REP-103 body axes (x along the view, y left, z up).
    It sits on the hand's -x face (a face the fingers do not slide across; in the usual top-down
    poses, e.g. the ready pose, the side toward the robot's base), 0.065 m off the hand axis and
    0.035 m along hand z. Its view is tilted 20 degrees from hand +z toward the hand axis, i.e.
    toward +x, so image "down" points at the fingers, the finger tips sit near the bottom of the
    image, and the robot's own base stays out of view when the hand points down.
    camera_optical_frame: centre of the front glass, REP-103 optical axes (z forward, x right,
    y down). In the hand frame its origin is (-0.0611, 0, 0.0458), its z axis (sin 20deg, 0,
    cos 20deg), x axis -y of the hand, y axis (cos 20deg, 0, -sin 20deg). Depth and colour share
    this one frame (the D405's RGB comes from the same module; the 9 mm offset of its left imager
    is not modelled). -->
  <link name="camera_link">
    <visual name="body">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.023 0.042 0.042"/></geometry>
      <material name="panda_black"/>
    </visual>
    <visual name="left_imager">
      <origin xyz="0.012 0.009 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.004" length="0.001"/></geometry>
      <material name="panda_grey"/>
    </visual>
    <visual name="right_imager">
      <origin xyz="0.012 -0.009 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.004" length="0.001"/></geometry>
      <material name="panda_grey"/>
    </visual>
    <collision name="camera_box">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.023 0.042 0.042"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="8.82e-06" ixy="0" ixz="0" iyy="5.732e-06" iyz="0" izz="5.732e-06"/>
    </inertial>
  </link>
  <joint name="camera_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="camera_link"/>
    <origin xyz="-0.065 0 0.035" rpy="0 -1.2217304763960306 0"/>
  </joint>
  <link name="camera_optical_frame"/>
  <joint name="camera_optical_joint" type="fixed">
    <parent link="camera_link"/>
    <child link="camera_optical_frame"/>
    <origin xyz="0.0115 0 0" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
</robot>
