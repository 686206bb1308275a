<?xml version="1.0"?>
<!--
  Franka Emika Panda arm with the Franka Hand and a wrist Intel RealSense D405, for vfas.

  Written for this project from published facts (docs/FACTS.md section 3); no existing URDF text
  was used, and no mesh files are needed: every shape is a box, cylinder or sphere.
  Units are SI (m, kg, rad, s, N, N*m); every revolute joint turns about its local z axis.

  Kinematics: joint origins (xyz, rpy) are Franka's published chain in URDF form; panda_link8 is
  the flange (0.107 m along link7 z), panda_hand sits on it turned by -pi/4 about z, the fingers
  slide along +y / -y of the hand from 0.0584 m, and panda_hand_tcp is 0.1034 m along hand z.
  Limits: lower/upper/velocity/effort of joints 1-7 are the FCI documentation's q_min, q_max,
  dq_max, tau_max. Acceleration, jerk and Cartesian limits have no place in URDF; see FACTS.md.
  Fingers: 0-0.04 m each (80 mm stroke), 0.2 m/s, 70 N (the hand's continuous grasp force).

  Inertial: masses and centres of mass of links 0-7 and the hand are the identified values of
  Gaz, Cognetti, Oliva, Robuffo Giordano, De Luca, "Dynamic identification of the Franka Emika
  Panda robot with retrieval of feasible parameters using penalty-based optimization",
  IEEE RA-L 4(4), 2019. That table gives no inertia tensors, so each tensor here is derived:
    - the link is taken as solid capsules of uniform density, the capsules of its collision model
      below, carrying the identified mass (split between capsules by volume);
    - a capsule of radius r and segment length l (axis a) with cylinder mass mc and sphere mass ms
      (the two hemispheres together) has
        I_a    = mc r^2/2 + ms 2r^2/5
        I_perp = mc (r^2/4 + l^2/12) + ms (2r^2/5 + l^2/4 + 3lr/8);
    - the capsules' tensors are summed about their common volume centroid (parallel axis theorem),
      the off-diagonal terms dropped (the diagonal of a physical tensor still satisfies the
      triangle inequality), and the result placed at the identified centre of mass with axes
      parallel to the link frame.
  The hand uses its body capsule only (its second capsule is the envelope of the fingers, which
  are links of their own). Fingers (0.015 kg each) and the camera (0.03 kg) are solid boxes of
  their collision boxes. panda_link8, panda_hand_tcp and camera_optical_frame are massless frames:
  a builder should merge fixed-joint children into their parents. KDL ignores the root link's
  inertia (kdl_parser warns about it); panda_link0 is fixed, so nothing depends on it.
  Joint damping (0.1 N*m*s/rad, 0.1 N*s/m for fingers) and friction (0.05 N*m) are small values
  for simulator damping, not identified ones.

  Collision: the capsule model of FACTS.md section 3, with no safety margin (planners add their
  own). URDF has no capsule primitive, so capsule N of a link (N counts from 0 in the order of
  FACTS.md) is written as three elements whose union is exactly the capsule:
    capsule_N_cyl   cylinder of radius r and length l, centred on the capsule centre, along its axis
    capsule_N_end0  sphere of radius r at centre - (l/2) axis
    capsule_N_end1  sphere of radius r at centre + (l/2) axis
  The hand's capsule_1 (r 0.02 m at z 0.10 m along y) is a coarse envelope of the finger region and
  fills the space between the fingers: grasp contacts belong to the finger boxes (finger_box, the
  inner face is the pad, at y = 0 of each finger frame, so the pads meet at q = 0), and a planner
  must not count an object held between the fingers as a hand collision.
-->
<robot name="panda">
  <material name="panda_white"><color rgba="0.95 0.95 0.95 1"/></material>
  <material name="panda_grey"><color rgba="0.6 0.6 0.62 1"/></material>
  <material name="panda_dark_grey"><color rgba="0.22 0.22 0.24 1"/></material>
  <material name="panda_black"><color rgba="0.05 0.05 0.05 1"/></material>

  <!-- ===== arm: panda_link0 (base) .. panda_link7, panda_link8 (flange) ===== -->
  <link name="panda_link0">
    <visual name="base_plate">
      <origin xyz="-0.065 0 0.005" rpy="0 0 0"/>
      <geometry><box size="0.23 0.19 0.01"/></geometry>
      <material name="panda_dark_grey"/>
    </visual>
    <visual name="column">
      <origin xyz="0 0 0.0725" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.135"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="rear_housing">
      <origin xyz="-0.09 0 0.06" rpy="0 0 0"/>
      <geometry><box size="0.1 0.11 0.1"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="connector">
      <origin xyz="-0.146 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.012 0.05 0.04"/></geometry>
      <material name="panda_dark_grey"/>
    </visual>
    <visual name="joint1_ring">
      <origin xyz="0 0 0.135" rpy="0 0 0"/>
      <geometry><cylinder radius="0.061" length="0.01"/></geometry>
      <material name="panda_dark_grey"/>
    </visual>
    <collision name="capsule_0_cyl">
      <origin xyz="-0.075 0 0.06" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.06" length="0.03"/></geometry>
    </collision>
    <collision name="capsule_0_end0">
      <origin xyz="-0.09 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="capsule_0_end1">
      <origin xyz="-0.06 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <inertial>
      <origin xyz="-0.041 -0.0001 0.05" rpy="0 0 0"/>
      <mass value="0.6298"/>
      <inertia ixx="0.0009687" ixy="0" ixz="0" iyy="0.001239" iyz="0" izz="0.001239"/>
    </inertial>
  </link>
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.1750" effort="87"/>
    <dynamics damping="0.1" friction="0.05"/>
  </joint>
  <link name="panda_link1">
    <visual name="column">
      <origin xyz="0 0 -0.0965" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.193"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="shoulder_dome">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="capsule_0_cyl">
      <origin xyz="0 0 -0.1915" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.283"/></geometry>
    </collision>
    <collision name="capsule_0_end0">
      <origin xyz="0 0 -0.333" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="capsule_0_end1">
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.0039 0.0021 -0.0476" rpy="0 0 0"/>
      <mass value="4.9707"/>
      <inertia ixx="0.05984" ixy="0" ixz="0" iyy="0.05984" iyz="0" izz="0.008553"/>
    </inertial>
  </link>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" velocity="2.1750" effort="87"/>
    <dynamics damping="0.1" friction="0.05"/>
  </joint>
  <link name="panda_link2">
    <visual name="shoulder">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="joint2_cap_0">
      <origin xyz="0 0 -0.061" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.004"/></geometry>
      <material name="panda_dark_grey"/>
    </visual>
    <visual name="joint2_cap_1">
      <origin xyz="0 0 0.061" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.004"/></geometry>
      <material name="panda_dark_grey"/>
    </visual>
    <collision name="capsule_0_cyl">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
    <collision name="capsule_0_end0">
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="capsule_0_end1">
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <inertial>
      <origin xyz="-0.0031 -0.0287 0.0035" rpy="0 0 0"/>
      <mass value="0.6469"/>
      <inertia ixx="0.002818" ixy="0" ixz="0" iyy="0.002818" iyz="0" izz="0.001071"/>
    </inertial>
  </link>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.1750" effort="87"/>
    <dynamics damping="0.1" friction="0.05"/>
  </joint>
  <link name="panda_link3">
    <visual name="upper_arm">
      <origin xyz="0 0 -0.135" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.27"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="joint3_ring">
      <origin xyz="0 0 -0.25" rpy="0 0 0"/>
      <geometry><cylinder radius="0.061" length="0.008"/></geometry>
      <material name="panda_dark_grey"/>
    </visual>
    <visual name="elbow_dome">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="elbow_bridge">
      <origin xyz="0.04125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.0825 0.1 0.1"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="capsule_0_cyl">
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.15"/></geometry>
    </collision>
    <collision name="capsule_0_end0">
      <origin xyz="0 0 -0.22" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="capsule_0_end1">
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.0275 0.0393 -0.0665" rpy="0 0 0"/>
      <mass value="3.2286"/>
      <inertia ixx="0.01757" ixy="0" ixz="0" iyy="0.01757" iyz="0" izz="0.005407"/>
    </inertial>
  </link>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" velocity="2.1750" effort="87"/>
    <dynamics damping="0.1" friction="0.05"/>
  </joint>
  <link name="panda_link4">
    <visual name="elbow">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="joint4_cap_0">
      <origin xyz="0 0 -0.061" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.004"/></geometry>
      <material name="panda_dark_grey"/>
    </visual>
    <visual name="joint4_cap_1">
      <origin xyz="0 0 0.061" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.004"/></geometry>
      <material name="panda_dark_grey"/>
    </visual>
    <visual name="forearm_bridge">
      <origin xyz="-0.04125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.0825 0.1 0.1"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="capsule_0_cyl">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
    <collision name="capsule_0_end0">
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="capsule_0_end1">
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <inertial>
      <origin xyz="-0.0532 0.1044 0.0275" rpy="0 0 0"/>
      <mass value="3.5879"/>
      <inertia ixx="0.01563" ixy="0" ixz="0" iyy="0.01563" iyz="0" izz="0.005942"/>
    </inertial>
  </link>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.6100" effort="12"/>
    <dynamics damping="0.1" friction="0.05"/>
  </joint>
  <link name="panda_link5">
    <visual name="forearm">
      <origin xyz="0 0 -0.26" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="forearm_end0">
      <origin xyz="0 0 -0.31" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="forearm_end1">
      <origin xyz="0 0 -0.21" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="strut">
      <origin xyz="0 0.08 -0.13" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.14"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="strut_end0">
      <origin xyz="0 0.08 -0.2" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="strut_end1">
      <origin xyz="0 0.08 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="joint5_ring">
      <origin xyz="0 0 -0.33" rpy="0 0 0"/>
      <geometry><cylinder radius="0.061" length="0.008"/></geometry>
      <material name="panda_dark_grey"/>
    </visual>
    <collision name="capsule_0_cyl">
      <origin xyz="0 0 -0.26" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
    </collision>
    <collision name="capsule_0_end0">
      <origin xyz="0 0 -0.31" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="capsule_0_end1">
      <origin xyz="0 0 -0.21" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="capsule_1_cyl">
      <origin xyz="0 0.08 -0.13" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.14"/></geometry>
    </collision>
    <collision name="capsule_1_end0">
      <origin xyz="0 0.08 -0.2" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
    <collision name="capsule_1_end1">
      <origin xyz="0 0.08 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
    <inertial>
      <origin xyz="-0.012 0.0411 -0.0384" rpy="0 0 0"/>
      <mass value="1.2259"/>
      <inertia ixx="0.007878" ixy="0" ixz="0" iyy="0.006915" iyz="0" izz="0.002738"/>
    </inertial>
  </link>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" velocity="2.6100" effort="12"/>
    <dynamics damping="0.1" friction="0.05"/>
  </joint>
  <link name="panda_link6">
    <visual name="wrist">
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.08"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="joint6_cap">
      <origin xyz="0 0 0.012" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.004"/></geometry>
      <material name="panda_dark_grey"/>
    </visual>
    <visual name="wrist_bridge">
      <origin xyz="0.044 0 0" rpy="0 0 0"/>
      <geometry><box size="0.088 0.08 0.08"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="capsule_0_cyl">
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.08"/></geometry>
    </collision>
    <collision name="capsule_0_end0">
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <collision name="capsule_0_end1">
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.0601 -0.0141 -0.0105" rpy="0 0 0"/>
      <mass value="1.6666"/>
      <inertia ixx="0.004159" ixy="0" ixz="0" iyy="0.004159" iyz="0" izz="0.001894"/>
    </inertial>
  </link>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.6100" effort="12"/>
    <dynamics damping="0.1" friction="0.05"/>
  </joint>
  <link name="panda_link7">
    <visual name="flange_column">
      <origin xyz="0 0 0.0175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.155"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="top_dome">
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual name="joint7_ring">
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.041" length="0.008"/></geometry>
      <material name="panda_dark_grey"/>
    </visual>
    <visual name="pilot_button">
      <origin xyz="0.055 0 0.082" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.04"/></geometry>
      <material name="panda_grey"/>
    </visual>
    <visual name="flange_plate">
      <origin xyz="0 0 0.101" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0315" length="0.012"/></geometry>
      <material name="panda_dark_grey"/>
    </visual>
    <collision name="capsule_0_cyl">
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.14"/></geometry>
    </collision>
    <collision name="capsule_0_end0">
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
    <collision name="capsule_0_end1">
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
    <collision name="capsule_1_cyl">
      <origin xyz="0.06 0 0.082" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.01"/></geometry>
    </collision>
    <collision name="capsule_1_end0">
      <origin xyz="0.055 0 0.082" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
    <collision name="capsule_1_end1">
      <origin xyz="0.065 0 0.082" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.0105 -0.0043 0.0616" rpy="0 0 0"/>
      <mass value="0.7355"/>
      <inertia ixx="0.002757" ixy="0" ixz="0" iyy="0.003057" iyz="0" izz="0.0008204"/>
    </inertial>
  </link>
  <link name="panda_link8"/>
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>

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
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/>
  </joint>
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
