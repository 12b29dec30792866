<?xml version="1.0"?>
<!--
  multiskill built-in model "hoap3": an APPROXIMATION of the Fujitsu HOAP-3 small humanoid robot,
  made for the planner (kinematic structure, proportions, masses, joint ranges). It is not the
  manufacturer's model: no meshes, box inertias, simplified link frames.

  Public HOAP-3 spec sheets: height 0.60 m, mass 8.8 kg, 28 DOF. Modelled here: 25 DOF
  (legs 6 + 6, arms 5 + 5, waist 1, neck 2); the hand grippers are not modelled as joints.
  Proportions, segment masses and joint ranges follow a public MATLAB model of the HOAP-3
  (hoap3_structure.m, numbers attributed to the HOAP-3 manual), rounded:
    sole -> ankle 0.040, ankle -> knee 0.105, knee -> hip 0.105 m; hip centres 0.039 m either side;
    waist pitch joint 0.055 m above and 0.035 m in front of the hip centres; shoulders 0.125 m above
    the waist joint, 0.111 m either side; upper arm 0.111 m, elbow -> hand tip 0.171 m (wrist yaw
    joint placed 0.110 m below the elbow); neck yaw 0.228 m above the waist joint; top of the head
    at 0.600 m. Sole usable area 0.13 x 0.075 m, centred 15 mm in front of and 5 mm outside the
    ankle. Segment masses sum to 8.8 kg.
  Where the source gives no number (neck ranges, the split of the forearm mass between forearm and
  hand, link inertias) the values are assumptions, marked in comments.

  Conventions: x forward, y left, z up (REP 103). Zero configuration = standing straight, arms
  hanging. Robot-style joint axes: every axis is +x, +y or +z at the zero pose on both sides; the
  ranges of the roll and yaw joints are mirrored between the left and the right.
  Collision geometry: capsules in hoap3.limbs.toml; the visuals here draw them.
-->
<robot name="hoap3">
  <material name="white"><color rgba="0.92 0.92 0.92 1"/></material>
  <material name="blue"><color rgba="0.20 0.35 0.70 1"/></material>
  <material name="dark"><color rgba="0.25 0.25 0.25 1"/></material>

  <!-- pelvis (root, floating base), 0.42 kg. Frame at the mid-point between the hip centres. -->
  <link name="pelvis">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.42"/>
      <inertia ixx="0.0005915" ixy="0" ixz="0" iyy="0.0002135" iyz="0" izz="0.00063"/>
    </inertial>
    <visual><origin xyz="0 0 0.03" rpy="0 1.570796 1.570796"/><geometry><cylinder radius="0.04" length="0.06"/></geometry><material name="blue"/></visual>
    <visual><origin xyz="0 -0.03 0.03" rpy="0 0 0"/><geometry><sphere radius="0.04"/></geometry><material name="blue"/></visual>
    <visual><origin xyz="0 0.03 0.03" rpy="0 0 0"/><geometry><sphere radius="0.04"/></geometry><material name="blue"/></visual>
  </link>

  <!-- chest (body with computer and batteries), 3.26 kg. Frame at the waist pitch joint. -->
  <link name="chest">
    <inertial>
      <origin xyz="-0.045 0 0.085" rpy="0 0 0"/>
      <mass value="3.26"/>
      <inertia ixx="0.0139093" ixy="0" ixz="0" iyy="0.0096713" iyz="0" izz="0.0096713"/>
    </inertial>
    <visual><origin xyz="-0.045 0 0.07" rpy="0 1.570796 1.570796"/><geometry><cylinder radius="0.045" length="0.07"/></geometry><material name="white"/></visual>
    <visual><origin xyz="-0.045 -0.035 0.07" rpy="0 0 0"/><geometry><sphere radius="0.045"/></geometry><material name="white"/></visual>
    <visual><origin xyz="-0.045 0.035 0.07" rpy="0 0 0"/><geometry><sphere radius="0.045"/></geometry><material name="white"/></visual>
    <visual><origin xyz="-0.045 0 0.125" rpy="0 1.570796 1.570796"/><geometry><cylinder radius="0.035" length="0.04"/></geometry><material name="white"/></visual>
    <visual><origin xyz="-0.045 -0.02 0.125" rpy="0 0 0"/><geometry><sphere radius="0.035"/></geometry><material name="white"/></visual>
    <visual><origin xyz="-0.045 0.02 0.125" rpy="0 0 0"/><geometry><sphere radius="0.035"/></geometry><material name="white"/></visual>
  </link>

  <!-- neck yaw motor, 0.07 kg -->
  <link name="neck_yaw_link">
    <inertial>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <mass value="0.07"/>
      <inertia ixx="0.0000105" ixy="0" ixz="0" iyy="0.0000105" iyz="0" izz="0.0000105"/>
    </inertial>
  </link>

  <!-- head (cameras), 0.40 kg. Frame on the neck pitch axis. -->
  <link name="head">
    <inertial>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0006733" ixy="0" ixz="0" iyy="0.0006033" iyz="0" izz="0.0007367"/>
    </inertial>
    <visual><origin xyz="-0.01 0 0.0075" rpy="0 0 0"/><geometry><cylinder radius="0.052" length="0.015"/></geometry><material name="dark"/></visual>
    <visual><origin xyz="-0.01 0 0" rpy="0 0 0"/><geometry><sphere radius="0.052"/></geometry><material name="dark"/></visual>
    <visual><origin xyz="-0.01 0 0.015" rpy="0 0 0"/><geometry><sphere radius="0.052"/></geometry><material name="dark"/></visual>
  </link>

  <!-- left shoulder pitch motor, 0.21 kg -->
  <link name="l_shoulder_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.21"/>
      <inertia ixx="0.0000875" ixy="0" ixz="0" iyy="0.0000875" iyz="0" izz="0.0000875"/>
    </inertial>
  </link>

  <!-- left shoulder roll link, 0.235 kg -->
  <link name="l_shoulder_roll_link">
    <inertial>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <mass value="0.235"/>
      <inertia ixx="0.000165" ixy="0" ixz="0" iyy="0.000165" iyz="0" izz="0.0000793"/>
    </inertial>
  </link>

  <!-- left upper arm (after the shoulder yaw), 0.195 kg. Frame at the shoulder centre. -->
  <link name="l_upper_arm">
    <inertial>
      <origin xyz="0 0 -0.075" rpy="0 0 0"/>
      <mass value="0.195"/>
      <inertia ixx="0.0001369" ixy="0" ixz="0" iyy="0.0001369" iyz="0" izz="0.0000658"/>
    </inertial>
    <visual><origin xyz="0 0 -0.06" rpy="0 3.141593 0"/><geometry><cylinder radius="0.025" length="0.06"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0 0 -0.03" rpy="0 0 0"/><geometry><sphere radius="0.025"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0 0 -0.09" rpy="0 0 0"/><geometry><sphere radius="0.025"/></geometry><material name="white"/></visual>
  </link>

  <!-- left forearm, 0.165 kg. Frame at the elbow centre. -->
  <link name="l_forearm">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="0.165"/>
      <inertia ixx="0.0001595" ixy="0" ixz="0" iyy="0.0001595" iyz="0" izz="0.000044"/>
    </inertial>
    <visual><origin xyz="0 0 -0.055" rpy="0 3.141593 0"/><geometry><cylinder radius="0.022" length="0.08"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0 0 -0.015" rpy="0 0 0"/><geometry><sphere radius="0.022"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0 0 -0.095" rpy="0 0 0"/><geometry><sphere radius="0.022"/></geometry><material name="white"/></visual>
  </link>

  <!-- left hand (gripper, not modelled as a joint), 0.05 kg. Frame on the forearm axis at the wrist. -->
  <link name="l_hand">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.0000217" ixy="0" ixz="0" iyy="0.0000187" iyz="0" izz="0.0000104"/>
    </inertial>
    <visual><origin xyz="0 0 -0.025" rpy="0 3.141593 0"/><geometry><cylinder radius="0.02" length="0.03"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0 0 -0.01" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0 0 -0.04" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry><material name="white"/></visual>
  </link>

  <!-- left hip yaw link, 0.06 kg -->
  <link name="l_hip_yaw_link">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="0.000009" ixy="0" ixz="0" iyy="0.000009" iyz="0" izz="0.000009"/>
    </inertial>
  </link>

  <!-- left hip roll link (pitch motor), 0.21 kg -->
  <link name="l_hip_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.21"/>
      <inertia ixx="0.0000875" ixy="0" ixz="0" iyy="0.0000875" iyz="0" izz="0.0000875"/>
    </inertial>
  </link>

  <!-- left thigh, 0.52 kg. Frame at the hip centre. -->
  <link name="l_thigh">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="0.52"/>
      <inertia ixx="0.0006337" ixy="0" ixz="0" iyy="0.0006337" iyz="0" izz="0.000312"/>
    </inertial>
    <visual><origin xyz="0 0 -0.0525" rpy="0 3.141593 0"/><geometry><cylinder radius="0.03" length="0.065"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0 0 -0.02" rpy="0 0 0"/><geometry><sphere radius="0.03"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0 0 -0.085" rpy="0 0 0"/><geometry><sphere radius="0.03"/></geometry><material name="white"/></visual>
  </link>

  <!-- left shank, 0.33 kg. Frame at the knee centre. -->
  <link name="l_shank">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="0.33"/>
      <inertia ixx="0.0003719" ixy="0" ixz="0" iyy="0.0003719" iyz="0" izz="0.0001375"/>
    </inertial>
    <visual><origin xyz="0 0 -0.05" rpy="0 3.141593 0"/><geometry><cylinder radius="0.028" length="0.07"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0 0 -0.015" rpy="0 0 0"/><geometry><sphere radius="0.028"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0 0 -0.085" rpy="0 0 0"/><geometry><sphere radius="0.028"/></geometry><material name="white"/></visual>
  </link>

  <!-- left ankle pitch link (roll motor), 0.195 kg -->
  <link name="l_ankle_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.195"/>
      <inertia ixx="0.0000813" ixy="0" ixz="0" iyy="0.0000813" iyz="0" izz="0.0000813"/>
    </inertial>
  </link>

  <!-- left foot, 0.155 kg. Frame at the ankle centre, 0.040 m above the sole. -->
  <link name="l_foot">
    <inertial>
      <origin xyz="0.015 0.005 -0.03" rpy="0 0 0"/>
      <mass value="0.155"/>
      <inertia ixx="0.0000778" ixy="0" ixz="0" iyy="0.0002235" iyz="0" izz="0.0002909"/>
    </inertial>
    <visual><origin xyz="0.015 -0.015 -0.023" rpy="0 1.570796 0"/><geometry><cylinder radius="0.015" length="0.1"/></geometry><material name="white"/></visual>
    <visual><origin xyz="-0.035 -0.015 -0.023" rpy="0 0 0"/><geometry><sphere radius="0.015"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0.065 -0.015 -0.023" rpy="0 0 0"/><geometry><sphere radius="0.015"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0.015 0.025 -0.023" rpy="0 1.570796 0"/><geometry><cylinder radius="0.015" length="0.1"/></geometry><material name="white"/></visual>
    <visual><origin xyz="-0.035 0.025 -0.023" rpy="0 0 0"/><geometry><sphere radius="0.015"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0.065 0.025 -0.023" rpy="0 0 0"/><geometry><sphere radius="0.015"/></geometry><material name="white"/></visual>
  </link>

  <!-- right shoulder pitch motor, 0.21 kg -->
  <link name="r_shoulder_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.21"/>
      <inertia ixx="0.0000875" ixy="0" ixz="0" iyy="0.0000875" iyz="0" izz="0.0000875"/>
    </inertial>
  </link>

  <!-- right shoulder roll link, 0.235 kg -->
  <link name="r_shoulder_roll_link">
    <inertial>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <mass value="0.235"/>
      <inertia ixx="0.000165" ixy="0" ixz="0" iyy="0.000165" iyz="0" izz="0.0000793"/>
    </inertial>
  </link>

  <!-- right upper arm (after the shoulder yaw), 0.195 kg. Frame at the shoulder centre. -->
  <link name="r_upper_arm">
    <inertial>
      <origin xyz="0 0 -0.075" rpy="0 0 0"/>
      <mass value="0.195"/>
      <inertia ixx="0.0001369" ixy="0" ixz="0" iyy="0.0001369" iyz="0" izz="0.0000658"/>
    </inertial>
    <visual><origin xyz="0 0 -0.06" rpy="0 3.141593 0"/><geometry><cylinder radius="0.025" length="0.06"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0 0 -0.03" rpy="0 0 0"/><geometry><sphere radius="0.025"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0 0 -0.09" rpy="0 0 0"/><geometry><sphere radius="0.025"/></geometry><material name="white"/></visual>
  </link>

  <!-- right forearm, 0.165 kg. Frame at the elbow centre. -->
  <link name="r_forearm">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="0.165"/>
      <inertia ixx="0.0001595" ixy="0" ixz="0" iyy="0.0001595" iyz="0" izz="0.000044"/>
    </inertial>
    <visual><origin xyz="0 0 -0.055" rpy="0 3.141593 0"/><geometry><cylinder radius="0.022" length="0.08"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0 0 -0.015" rpy="0 0 0"/><geometry><sphere radius="0.022"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0 0 -0.095" rpy="0 0 0"/><geometry><sphere radius="0.022"/></geometry><material name="white"/></visual>
  </link>

  <!-- right hand (gripper, not modelled as a joint), 0.05 kg. Frame on the forearm axis at the wrist. -->
  <link name="r_hand">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.0000217" ixy="0" ixz="0" iyy="0.0000187" iyz="0" izz="0.0000104"/>
    </inertial>
    <visual><origin xyz="0 0 -0.025" rpy="0 3.141593 0"/><geometry><cylinder radius="0.02" length="0.03"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0 0 -0.01" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0 0 -0.04" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry><material name="white"/></visual>
  </link>

  <!-- right hip yaw link, 0.06 kg -->
  <link name="r_hip_yaw_link">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="0.000009" ixy="0" ixz="0" iyy="0.000009" iyz="0" izz="0.000009"/>
    </inertial>
  </link>

  <!-- right hip roll link (pitch motor), 0.21 kg -->
  <link name="r_hip_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.21"/>
      <inertia ixx="0.0000875" ixy="0" ixz="0" iyy="0.0000875" iyz="0" izz="0.0000875"/>
    </inertial>
  </link>

  <!-- right thigh, 0.52 kg. Frame at the hip centre. -->
  <link name="r_thigh">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="0.52"/>
      <inertia ixx="0.0006337" ixy="0" ixz="0" iyy="0.0006337" iyz="0" izz="0.000312"/>
    </inertial>
    <visual><origin xyz="0 0 -0.0525" rpy="0 3.141593 0"/><geometry><cylinder radius="0.03" length="0.065"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0 0 -0.02" rpy="0 0 0"/><geometry><sphere radius="0.03"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0 0 -0.085" rpy="0 0 0"/><geometry><sphere radius="0.03"/></geometry><material name="white"/></visual>
  </link>

  <!-- right shank, 0.33 kg. Frame at the knee centre. -->
  <link name="r_shank">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="0.33"/>
      <inertia ixx="0.0003719" ixy="0" ixz="0" iyy="0.0003719" iyz="0" izz="0.0001375"/>
    </inertial>
    <visual><origin xyz="0 0 -0.05" rpy="0 3.141593 0"/><geometry><cylinder radius="0.028" length="0.07"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0 0 -0.015" rpy="0 0 0"/><geometry><sphere radius="0.028"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0 0 -0.085" rpy="0 0 0"/><geometry><sphere radius="0.028"/></geometry><material name="white"/></visual>
  </link>

  <!-- right ankle pitch link (roll motor), 0.195 kg -->
  <link name="r_ankle_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.195"/>
      <inertia ixx="0.0000813" ixy="0" ixz="0" iyy="0.0000813" iyz="0" izz="0.0000813"/>
    </inertial>
  </link>

  <!-- right foot, 0.155 kg. Frame at the ankle centre, 0.040 m above the sole. -->
  <link name="r_foot">
    <inertial>
      <origin xyz="0.015 -0.005 -0.03" rpy="0 0 0"/>
      <mass value="0.155"/>
      <inertia ixx="0.0000778" ixy="0" ixz="0" iyy="0.0002235" iyz="0" izz="0.0002909"/>
    </inertial>
    <visual><origin xyz="0.015 -0.025 -0.023" rpy="0 1.570796 0"/><geometry><cylinder radius="0.015" length="0.1"/></geometry><material name="white"/></visual>
    <visual><origin xyz="-0.035 -0.025 -0.023" rpy="0 0 0"/><geometry><sphere radius="0.015"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0.065 -0.025 -0.023" rpy="0 0 0"/><geometry><sphere radius="0.015"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0.015 0.015 -0.023" rpy="0 1.570796 0"/><geometry><cylinder radius="0.015" length="0.1"/></geometry><material name="white"/></visual>
    <visual><origin xyz="-0.035 0.015 -0.023" rpy="0 0 0"/><geometry><sphere radius="0.015"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0.065 0.015 -0.023" rpy="0 0 0"/><geometry><sphere radius="0.015"/></geometry><material name="white"/></visual>
  </link>

  <!-- waist: 1 DOF, pitch (+ = bend forward), -1..90 deg. -->
  <joint name="waist_pitch" type="revolute">
    <parent link="pelvis"/>
    <child link="chest"/>
    <origin xyz="0.035 0 0.055" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.0175" upper="1.5708" effort="4.5" velocity="6"/>
  </joint>

  <!-- neck: yaw (+ = look left) then pitch (+ = look down). Limits assumed (not from a spec sheet). -->
  <joint name="neck_yaw" type="revolute">
    <parent link="chest"/>
    <child link="neck_yaw_link"/>
    <origin xyz="-0.035 0 0.228" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="3" velocity="6"/>
  </joint>

  <joint name="neck_pitch" type="revolute">
    <parent link="neck_yaw_link"/>
    <child link="head"/>
    <origin xyz="0.015 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5236" upper="0.7854" effort="3" velocity="6"/>
  </joint>

  <!-- left arm (5 DOF): shoulder pitch (- = arm forward/up), roll (+ = toward +y), yaw (about the upper arm), -->
  <!-- elbow pitch (- = flexion), wrist yaw (about the forearm axis). The three shoulder axes intersect at the -->
  <!-- shoulder centre. -->
  <joint name="l_shoulder_pitch" type="revolute">
    <parent link="chest"/>
    <child link="l_shoulder_pitch_link"/>
    <origin xyz="-0.035 0.111 0.125" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6354" upper="1.5882" effort="3" velocity="6"/>
  </joint>

  <joint name="l_shoulder_roll" type="revolute">
    <parent link="l_shoulder_pitch_link"/>
    <child link="l_shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.0175" upper="1.6755" effort="3" velocity="6"/>
  </joint>

  <joint name="l_shoulder_yaw" type="revolute">
    <parent link="l_shoulder_roll_link"/>
    <child link="l_upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5882" upper="1.5882" effort="3" velocity="6"/>
  </joint>

  <joint name="l_elbow" type="revolute">
    <parent link="l_upper_arm"/>
    <child link="l_forearm"/>
    <origin xyz="0 0 -0.111" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0071" upper="0" effort="3" velocity="6"/>
  </joint>

  <joint name="l_wrist_yaw" type="revolute">
    <parent link="l_forearm"/>
    <child link="l_hand"/>
    <origin xyz="0 0 -0.11" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0472" upper="1.0472" effort="0.36" velocity="6"/>
  </joint>

  <!-- left leg (6 DOF): hip yaw (+ = toes to the left), hip roll (+ = toward +y), hip pitch (- = thigh forward), -->
  <!-- knee (+ = flexion), ankle pitch (- = toes up), ankle roll. The hip axes intersect at the hip centre, -->
  <!-- the ankle axes at the ankle centre. -->
  <joint name="l_hip_yaw" type="revolute">
    <parent link="pelvis"/>
    <child link="l_hip_yaw_link"/>
    <origin xyz="0 0.039 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.5411" upper="1.5882" effort="3" velocity="6"/>
  </joint>

  <joint name="l_hip_roll" type="revolute">
    <parent link="l_hip_yaw_link"/>
    <child link="l_hip_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.3665" upper="0.5411" effort="4.5" velocity="6"/>
  </joint>

  <joint name="l_hip_pitch" type="revolute">
    <parent link="l_hip_roll_link"/>
    <child link="l_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.4312" upper="1.2392" effort="4.5" velocity="6"/>
  </joint>

  <joint name="l_knee" type="revolute">
    <parent link="l_thigh"/>
    <child link="l_shank"/>
    <origin xyz="0 0 -0.105" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.2689" effort="4.5" velocity="6"/>
  </joint>

  <joint name="l_ankle_pitch" type="revolute">
    <parent link="l_shank"/>
    <child link="l_ankle_pitch_link"/>
    <origin xyz="0 0 -0.105" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0647" upper="1.0647" effort="4.5" velocity="6"/>
  </joint>

  <joint name="l_ankle_roll" type="revolute">
    <parent link="l_ankle_pitch_link"/>
    <child link="l_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.4363" upper="0.4363" effort="3" velocity="6"/>
  </joint>

  <!-- right arm (5 DOF): shoulder pitch (- = arm forward/up), roll (+ = toward +y), yaw (about the upper arm), -->
  <!-- elbow pitch (- = flexion), wrist yaw (about the forearm axis). The three shoulder axes intersect at the -->
  <!-- shoulder centre. -->
  <joint name="r_shoulder_pitch" type="revolute">
    <parent link="chest"/>
    <child link="r_shoulder_pitch_link"/>
    <origin xyz="-0.035 -0.111 0.125" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6354" upper="1.5882" effort="3" velocity="6"/>
  </joint>

  <joint name="r_shoulder_roll" type="revolute">
    <parent link="r_shoulder_pitch_link"/>
    <child link="r_shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.6755" upper="0.0175" effort="3" velocity="6"/>
  </joint>

  <joint name="r_shoulder_yaw" type="revolute">
    <parent link="r_shoulder_roll_link"/>
    <child link="r_upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5882" upper="1.5882" effort="3" velocity="6"/>
  </joint>

  <joint name="r_elbow" type="revolute">
    <parent link="r_upper_arm"/>
    <child link="r_forearm"/>
    <origin xyz="0 0 -0.111" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0071" upper="0" effort="3" velocity="6"/>
  </joint>

  <joint name="r_wrist_yaw" type="revolute">
    <parent link="r_forearm"/>
    <child link="r_hand"/>
    <origin xyz="0 0 -0.11" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0472" upper="1.0472" effort="0.36" velocity="6"/>
  </joint>

  <!-- right leg (6 DOF): hip yaw (+ = toes to the left), hip roll (+ = toward +y), hip pitch (- = thigh forward), -->
  <!-- knee (+ = flexion), ankle pitch (- = toes up), ankle roll. The hip axes intersect at the hip centre, -->
  <!-- the ankle axes at the ankle centre. -->
  <joint name="r_hip_yaw" type="revolute">
    <parent link="pelvis"/>
    <child link="r_hip_yaw_link"/>
    <origin xyz="0 -0.039 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5882" upper="0.5411" effort="3" velocity="6"/>
  </joint>

  <joint name="r_hip_roll" type="revolute">
    <parent link="r_hip_yaw_link"/>
    <child link="r_hip_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5411" upper="0.3665" effort="4.5" velocity="6"/>
  </joint>

  <joint name="r_hip_pitch" type="revolute">
    <parent link="r_hip_roll_link"/>
    <child link="r_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.4312" upper="1.2392" effort="4.5" velocity="6"/>
  </joint>

  <joint name="r_knee" type="revolute">
    <parent link="r_thigh"/>
    <child link="r_shank"/>
    <origin xyz="0 0 -0.105" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.2689" effort="4.5" velocity="6"/>
  </joint>

  <joint name="r_ankle_pitch" type="revolute">
    <parent link="r_shank"/>
    <child link="r_ankle_pitch_link"/>
    <origin xyz="0 0 -0.105" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0647" upper="1.0647" effort="4.5" velocity="6"/>
  </joint>

  <joint name="r_ankle_roll" type="revolute">
    <parent link="r_ankle_pitch_link"/>
    <child link="r_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.4363" upper="0.4363" effort="3" velocity="6"/>
  </joint>
</robot>
