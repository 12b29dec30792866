<?xml version="1.0"?>
<!--
  multiskill built-in model "human": a virtual male adult, stature 1.75 m, mass 75.0 kg.

  Segment lengths, masses, centre-of-mass locations and radii of gyration: de Leva P. (1996),
  "Adjustments to Zatsiorsky-Seluyanov's segment inertia parameters", J. Biomech. 29(9):1223-1230,
  Table 4 (males; reference subject 1.741 m, 73.0 kg). Lengths scaled by 1.75/1.741, masses are the
  de Leva mass fractions times 75.0 kg (the fractions sum to 100%).
  Choices not in de Leva: ankle centre 0.080 m above the sole; hip centres 0.085 m either side of the
  mid-hip point; shoulder centres 0.180 m either side of the mid-line, 1.400 m above the floor; heel
  0.055 m behind the ankle centre. The three trunk segments (lower/middle/upper) keep their de Leva
  proportions but are scaled by 0.9319 along the vertical so that the stature is exactly 1.75 m
  (de Leva's segment lengths are measured between surface landmarks and do not stack vertically).
  Moments of inertia: de Leva radii of gyration (sagittal = about the antero-posterior axis,
  transverse = about the medio-lateral axis, longitudinal = about the segment axis).

  Conventions: x forward, y left, z up (REP 103). Zero configuration = standing straight, arms
  hanging beside the body, palms facing the thighs, thumbs forward, feet parallel and flat.
  Joint signs mirror between the sides: + means the same anatomical motion on the left and the right.
  Ball joints (shoulder, wrist, hip, ankle) are three revolute joints with intersecting axes; their
  anatomical limits are swing-twist cones in human.limbs.toml; the URDF hinge ranges only bound each
  axis (wide enough to reach every orientation the cone allows).
  Collision geometry: capsules in human.limbs.toml (URDF has no capsule); the visuals here draw them.
  Links named *_link between the joints of one ball joint are pure frames (zero mass).
-->
<robot name="human">
  <material name="body"><color rgba="0.80 0.65 0.55 1"/></material>
  <material name="cloth"><color rgba="0.30 0.40 0.60 1"/></material>
  <material name="dark"><color rgba="0.25 0.25 0.25 1"/></material>

  <!-- pelvis (root, floating base): de Leva "lower trunk" OMPH->MIDH, mass 11.17% of body mass = 8.377 kg. -->
  <!-- Frame at MIDH (mid-point between the hip joint centres); CM 61.15% of OMPH->MIDH from OMPH. -->
  <link name="pelvis">
    <inertial>
      <origin xyz="0 0 0.05304" rpy="0 0 0"/>
      <mass value="8.3775"/>
      <inertia ixx="0.0679614" ixy="0" ixz="0" iyy="0.0545526" iyz="0" izz="0.0619139"/>
    </inertial>
    <visual><origin xyz="-0.01 0 0.05" rpy="0 1.570796 1.570796"/><geometry><cylinder radius="0.09" length="0.14"/></geometry><material name="cloth"/></visual>
    <visual><origin xyz="-0.01 -0.07 0.05" rpy="0 0 0"/><geometry><sphere radius="0.09"/></geometry><material name="cloth"/></visual>
    <visual><origin xyz="-0.01 0.07 0.05" rpy="0 0 0"/><geometry><sphere radius="0.09"/></geometry><material name="cloth"/></visual>
  </link>

  <!-- pure frame between the lumbar joints (no mass) -->
  <link name="lumbar_flex_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- pure frame between the lumbar joints (no mass) -->
  <link name="lumbar_lat_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- chest: de Leva "middle trunk" (XYPH->OMPH, 16.33%) + "upper trunk" (CERV->XYPH, 15.96%) = 24.217 kg. -->
  <!-- Frame at the lumbar joint centre (OMPH level). Inertia: both segments combined (parallel axes). -->
  <link name="chest">
    <inertial>
      <origin xyz="0 0 0.23438" rpy="0 0 0"/>
      <mass value="24.2175"/>
      <inertia ixx="0.8742747" ixy="0" ixz="0" iyy="0.6077677" iyz="0" izz="0.4337128"/>
    </inertial>
    <visual><origin xyz="0 0 0.08" rpy="0 1.570796 1.570796"/><geometry><cylinder radius="0.1" length="0.1"/></geometry><material name="cloth"/></visual>
    <visual><origin xyz="0 -0.05 0.08" rpy="0 0 0"/><geometry><sphere radius="0.1"/></geometry><material name="cloth"/></visual>
    <visual><origin xyz="0 0.05 0.08" rpy="0 0 0"/><geometry><sphere radius="0.1"/></geometry><material name="cloth"/></visual>
    <visual><origin xyz="0 0 0.19" rpy="0 1.570796 1.570796"/><geometry><cylinder radius="0.11" length="0.07"/></geometry><material name="cloth"/></visual>
    <visual><origin xyz="0 -0.035 0.19" rpy="0 0 0"/><geometry><sphere radius="0.11"/></geometry><material name="cloth"/></visual>
    <visual><origin xyz="0 0.035 0.19" rpy="0 0 0"/><geometry><sphere radius="0.11"/></geometry><material name="cloth"/></visual>
    <visual><origin xyz="-0.03 0 0.32" rpy="0 1.570796 1.570796"/><geometry><cylinder radius="0.075" length="0.06"/></geometry><material name="cloth"/></visual>
    <visual><origin xyz="-0.03 -0.03 0.32" rpy="0 0 0"/><geometry><sphere radius="0.075"/></geometry><material name="cloth"/></visual>
    <visual><origin xyz="-0.03 0.03 0.32" rpy="0 0 0"/><geometry><sphere radius="0.075"/></geometry><material name="cloth"/></visual>
  </link>

  <!-- pure frame between the neck joints (no mass) -->
  <link name="neck_flex_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- pure frame between the neck joints (no mass) -->
  <link name="neck_lat_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- head: de Leva "head" (head + neck, VERT->CERV = 0.2442 m), mass 6.94% = 5.205 kg. -->
  <!-- Frame at the neck joint centre (CERV level); the vertex (top of the head) is at z = +0.2442. -->
  <link name="head">
    <inertial>
      <origin xyz="0 0 0.09827" rpy="0 0 0"/>
      <mass value="5.205"/>
      <inertia ixx="0.0406604" ixy="0" ixz="0" iyy="0.0438662" iyz="0" izz="0.0302039"/>
    </inertial>
    <visual><origin xyz="0 0 0.03" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.06"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 0.06" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0.01 0 0.1246" rpy="0 0 0"/><geometry><cylinder radius="0.095" length="0.0492"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0.01 0 0.1" rpy="0 0 0"/><geometry><sphere radius="0.095"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0.01 0 0.1492" rpy="0 0 0"/><geometry><sphere radius="0.095"/></geometry><material name="body"/></visual>
  </link>

  <!-- pure frame between the left shoulder joints (no mass) -->
  <link name="l_shoulder_flex_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- pure frame between the left shoulder joints (no mass) -->
  <link name="l_shoulder_abd_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- left upper arm: de Leva SJC->EJC = 0.2832 m, mass 2.71% = 2.0325 kg, CM 57.72% from SJC. -->
  <!-- Frame at the shoulder centre (all three shoulder axes intersect here). -->
  <link name="l_upper_arm">
    <inertial>
      <origin xyz="0 0 -0.16346" rpy="0 0 0"/>
      <mass value="2.0325"/>
      <inertia ixx="0.0132365" ixy="0" ixz="0" iyy="0.011792" iyz="0" izz="0.0040682"/>
    </inertial>
    <visual><origin xyz="0 0 -0.16" rpy="0 3.141593 0"/><geometry><cylinder radius="0.045" length="0.18"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 -0.07" rpy="0 0 0"/><geometry><sphere radius="0.045"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 -0.25" rpy="0 0 0"/><geometry><sphere radius="0.045"/></geometry><material name="body"/></visual>
  </link>

  <!-- left forearm: de Leva EJC->WJC = 0.2703 m, mass 1.62% = 1.2150 kg, CM 45.74% from EJC. Frame at the elbow centre. -->
  <link name="l_forearm">
    <inertial>
      <origin xyz="0 0 -0.12364" rpy="0 0 0"/>
      <mass value="1.215"/>
      <inertia ixx="0.0062334" ixy="0" ixz="0" iyy="0.0067617" iyz="0" izz="0.0012996"/>
    </inertial>
    <visual><origin xyz="0 0 -0.1275" rpy="0 3.141593 0"/><geometry><cylinder radius="0.038" length="0.215"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 -0.02" rpy="0 0 0"/><geometry><sphere radius="0.038"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 -0.235" rpy="0 0 0"/><geometry><sphere radius="0.038"/></geometry><material name="body"/></visual>
  </link>

  <!-- pure frame between the left wrist joints (no mass) -->
  <link name="l_forearm_twist_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- pure frame between the left wrist joints (no mass) -->
  <link name="l_wrist_flex_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- left hand: de Leva WJC->MET3 = 0.0866 m, mass 0.61% = 0.4575 kg, CM 79.00% from WJC. -->
  <!-- Frame at the wrist centre (forearm-twist, flexion and deviation axes intersect here). -->
  <!-- At the zero pose the palm faces the thigh (-y for the left hand, +y for the right), thumb forward (+x). -->
  <link name="l_hand">
    <inertial>
      <origin xyz="0 0 -0.06841" rpy="0 0 0"/>
      <mass value="0.4575"/>
      <inertia ixx="0.0009039" ixy="0" ixz="0" iyy="0.0013546" iyz="0" izz="0.0005523"/>
    </inertial>
    <visual><origin xyz="0 0 -0.0925" rpy="0 3.141593 0"/><geometry><cylinder radius="0.03" length="0.125"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 -0.03" rpy="0 0 0"/><geometry><sphere radius="0.03"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 -0.155" rpy="0 0 0"/><geometry><sphere radius="0.03"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0.0025 0 -0.06" rpy="0 1.570796 0"/><geometry><cylinder radius="0.025" length="0.045"/></geometry><material name="body"/></visual>
    <visual><origin xyz="-0.02 0 -0.06" rpy="0 0 0"/><geometry><sphere radius="0.025"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0.025 0 -0.06" rpy="0 0 0"/><geometry><sphere radius="0.025"/></geometry><material name="body"/></visual>
  </link>

  <!-- pure frame between the left hip joints (no mass) -->
  <link name="l_hip_flex_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- pure frame between the left hip joints (no mass) -->
  <link name="l_hip_abd_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- left thigh: de Leva HJC->KJC = 0.4244 m, mass 14.16% = 10.6200 kg, CM 40.95% from HJC. Frame at the hip centre. -->
  <link name="l_thigh">
    <inertial>
      <origin xyz="0 0 -0.17379" rpy="0 0 0"/>
      <mass value="10.62"/>
      <inertia ixx="0.2070291" ixy="0" ixz="0" iyy="0.2070291" iyz="0" izz="0.0424631"/>
    </inertial>
    <visual><origin xyz="0 0 -0.205" rpy="0 3.141593 0"/><geometry><cylinder radius="0.07" length="0.31"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><sphere radius="0.07"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 -0.36" rpy="0 0 0"/><geometry><sphere radius="0.07"/></geometry><material name="body"/></visual>
  </link>

  <!-- left shank: de Leva KJC->LMAL = 0.4362 m, mass 4.33% = 3.2475 kg, CM 44.59% from KJC. Frame at the knee centre. -->
  <link name="l_shank">
    <inertial>
      <origin xyz="0 0 -0.1945" rpy="0 0 0"/>
      <mass value="3.2475"/>
      <inertia ixx="0.0401872" ixy="0" ixz="0" iyy="0.0383183" iyz="0" izz="0.0065566"/>
    </inertial>
    <visual><origin xyz="0 0 -0.2" rpy="0 3.141593 0"/><geometry><cylinder radius="0.05" length="0.34"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 -0.03" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 -0.37" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry><material name="body"/></visual>
  </link>

  <!-- pure frame between the left ankle joints (no mass) -->
  <link name="l_ankle_flex_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- pure frame between the left ankle joints (no mass) -->
  <link name="l_ankle_rot_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- left foot: de Leva HEEL->TTIP = 0.2594 m, mass 1.37% = 1.0275 kg, CM 44.15% from the heel. -->
  <!-- Frame at the ankle centre, 0.080 m above the sole; heel at x = -0.055, toe tip at x = 0.2044. -->
  <link name="l_foot">
    <inertial>
      <origin xyz="0.05953 0 -0.045" rpy="0 0 0"/>
      <mass value="1.0275"/>
      <inertia ixx="0.0010634" ixy="0" ixz="0" iyy="0.0041512" iyz="0" izz="0.0045678"/>
    </inertial>
    <visual><origin xyz="0.0747 0 -0.043" rpy="0 1.570796 0"/><geometry><cylinder radius="0.035" length="0.1894"/></geometry><material name="body"/></visual>
    <visual><origin xyz="-0.02 0 -0.043" rpy="0 0 0"/><geometry><sphere radius="0.035"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0.1694 0 -0.043" rpy="0 0 0"/><geometry><sphere radius="0.035"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0.13 0 -0.05" rpy="0 1.570796 1.570796"/><geometry><cylinder radius="0.028" length="0.06"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0.13 -0.03 -0.05" rpy="0 0 0"/><geometry><sphere radius="0.028"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0.13 0.03 -0.05" rpy="0 0 0"/><geometry><sphere radius="0.028"/></geometry><material name="body"/></visual>
  </link>

  <!-- pure frame between the right shoulder joints (no mass) -->
  <link name="r_shoulder_flex_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- pure frame between the right shoulder joints (no mass) -->
  <link name="r_shoulder_abd_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- right upper arm: de Leva SJC->EJC = 0.2832 m, mass 2.71% = 2.0325 kg, CM 57.72% from SJC. -->
  <!-- Frame at the shoulder centre (all three shoulder axes intersect here). -->
  <link name="r_upper_arm">
    <inertial>
      <origin xyz="0 0 -0.16346" rpy="0 0 0"/>
      <mass value="2.0325"/>
      <inertia ixx="0.0132365" ixy="0" ixz="0" iyy="0.011792" iyz="0" izz="0.0040682"/>
    </inertial>
    <visual><origin xyz="0 0 -0.16" rpy="0 3.141593 0"/><geometry><cylinder radius="0.045" length="0.18"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 -0.07" rpy="0 0 0"/><geometry><sphere radius="0.045"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 -0.25" rpy="0 0 0"/><geometry><sphere radius="0.045"/></geometry><material name="body"/></visual>
  </link>

  <!-- right forearm: de Leva EJC->WJC = 0.2703 m, mass 1.62% = 1.2150 kg, CM 45.74% from EJC. Frame at the elbow centre. -->
  <link name="r_forearm">
    <inertial>
      <origin xyz="0 0 -0.12364" rpy="0 0 0"/>
      <mass value="1.215"/>
      <inertia ixx="0.0062334" ixy="0" ixz="0" iyy="0.0067617" iyz="0" izz="0.0012996"/>
    </inertial>
    <visual><origin xyz="0 0 -0.1275" rpy="0 3.141593 0"/><geometry><cylinder radius="0.038" length="0.215"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 -0.02" rpy="0 0 0"/><geometry><sphere radius="0.038"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 -0.235" rpy="0 0 0"/><geometry><sphere radius="0.038"/></geometry><material name="body"/></visual>
  </link>

  <!-- pure frame between the right wrist joints (no mass) -->
  <link name="r_forearm_twist_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- pure frame between the right wrist joints (no mass) -->
  <link name="r_wrist_flex_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- right hand: de Leva WJC->MET3 = 0.0866 m, mass 0.61% = 0.4575 kg, CM 79.00% from WJC. -->
  <!-- Frame at the wrist centre (forearm-twist, flexion and deviation axes intersect here). -->
  <!-- At the zero pose the palm faces the thigh (-y for the left hand, +y for the right), thumb forward (+x). -->
  <link name="r_hand">
    <inertial>
      <origin xyz="0 0 -0.06841" rpy="0 0 0"/>
      <mass value="0.4575"/>
      <inertia ixx="0.0009039" ixy="0" ixz="0" iyy="0.0013546" iyz="0" izz="0.0005523"/>
    </inertial>
    <visual><origin xyz="0 0 -0.0925" rpy="0 3.141593 0"/><geometry><cylinder radius="0.03" length="0.125"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 -0.03" rpy="0 0 0"/><geometry><sphere radius="0.03"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 -0.155" rpy="0 0 0"/><geometry><sphere radius="0.03"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0.0025 0 -0.06" rpy="0 1.570796 0"/><geometry><cylinder radius="0.025" length="0.045"/></geometry><material name="body"/></visual>
    <visual><origin xyz="-0.02 0 -0.06" rpy="0 0 0"/><geometry><sphere radius="0.025"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0.025 0 -0.06" rpy="0 0 0"/><geometry><sphere radius="0.025"/></geometry><material name="body"/></visual>
  </link>

  <!-- pure frame between the right hip joints (no mass) -->
  <link name="r_hip_flex_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- pure frame between the right hip joints (no mass) -->
  <link name="r_hip_abd_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- right thigh: de Leva HJC->KJC = 0.4244 m, mass 14.16% = 10.6200 kg, CM 40.95% from HJC. Frame at the hip centre. -->
  <link name="r_thigh">
    <inertial>
      <origin xyz="0 0 -0.17379" rpy="0 0 0"/>
      <mass value="10.62"/>
      <inertia ixx="0.2070291" ixy="0" ixz="0" iyy="0.2070291" iyz="0" izz="0.0424631"/>
    </inertial>
    <visual><origin xyz="0 0 -0.205" rpy="0 3.141593 0"/><geometry><cylinder radius="0.07" length="0.31"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><sphere radius="0.07"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 -0.36" rpy="0 0 0"/><geometry><sphere radius="0.07"/></geometry><material name="body"/></visual>
  </link>

  <!-- right shank: de Leva KJC->LMAL = 0.4362 m, mass 4.33% = 3.2475 kg, CM 44.59% from KJC. Frame at the knee centre. -->
  <link name="r_shank">
    <inertial>
      <origin xyz="0 0 -0.1945" rpy="0 0 0"/>
      <mass value="3.2475"/>
      <inertia ixx="0.0401872" ixy="0" ixz="0" iyy="0.0383183" iyz="0" izz="0.0065566"/>
    </inertial>
    <visual><origin xyz="0 0 -0.2" rpy="0 3.141593 0"/><geometry><cylinder radius="0.05" length="0.34"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 -0.03" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0 0 -0.37" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry><material name="body"/></visual>
  </link>

  <!-- pure frame between the right ankle joints (no mass) -->
  <link name="r_ankle_flex_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- pure frame between the right ankle joints (no mass) -->
  <link name="r_ankle_rot_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- right foot: de Leva HEEL->TTIP = 0.2594 m, mass 1.37% = 1.0275 kg, CM 44.15% from the heel. -->
  <!-- Frame at the ankle centre, 0.080 m above the sole; heel at x = -0.055, toe tip at x = 0.2044. -->
  <link name="r_foot">
    <inertial>
      <origin xyz="0.05953 0 -0.045" rpy="0 0 0"/>
      <mass value="1.0275"/>
      <inertia ixx="0.0010634" ixy="0" ixz="0" iyy="0.0041512" iyz="0" izz="0.0045678"/>
    </inertial>
    <visual><origin xyz="0.0747 0 -0.043" rpy="0 1.570796 0"/><geometry><cylinder radius="0.035" length="0.1894"/></geometry><material name="body"/></visual>
    <visual><origin xyz="-0.02 0 -0.043" rpy="0 0 0"/><geometry><sphere radius="0.035"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0.1694 0 -0.043" rpy="0 0 0"/><geometry><sphere radius="0.035"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0.13 0 -0.05" rpy="0 1.570796 1.570796"/><geometry><cylinder radius="0.028" length="0.06"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0.13 -0.03 -0.05" rpy="0 0 0"/><geometry><sphere radius="0.028"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0.13 0.03 -0.05" rpy="0 0 0"/><geometry><sphere radius="0.028"/></geometry><material name="body"/></visual>
  </link>

  <!-- Lumbar spine: 3 revolute joints with intersecting axes at the lumbar centre (OMPH level). -->
  <!-- lumbar_flex: + = bend forward. lumbar_lat: + = lean to the right. lumbar_rot: + = turn to the left. -->
  <!-- Limits: AAOS thoracolumbar ROM (flexion 80, extension 25, lateral flexion 35, rotation 45 deg). -->
  <joint name="lumbar_flex" type="revolute">
    <parent link="pelvis"/>
    <child link="lumbar_flex_link"/>
    <origin xyz="0 0 0.1365" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.4363" upper="1.3963" effort="200" velocity="6"/>
  </joint>

  <joint name="lumbar_lat" type="revolute">
    <parent link="lumbar_flex_link"/>
    <child link="lumbar_lat_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6109" upper="0.6109" effort="200" velocity="6"/>
  </joint>

  <joint name="lumbar_rot" type="revolute">
    <parent link="lumbar_lat_link"/>
    <child link="chest"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7854" upper="0.7854" effort="200" velocity="6"/>
  </joint>

  <!-- Neck: 3 revolute joints intersecting at the neck centre (CERV level). + = flex forward / lean right / turn left. -->
  <!-- Limits: AAOS cervical ROM (flexion 45, extension 45, lateral flexion 45, rotation 60 deg). -->
  <joint name="neck_flex" type="revolute">
    <parent link="chest"/>
    <child link="neck_flex_link"/>
    <origin xyz="0 0 0.4287" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.7854" upper="0.7854" effort="30" velocity="6"/>
  </joint>

  <joint name="neck_lat" type="revolute">
    <parent link="neck_flex_link"/>
    <child link="neck_lat_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.7854" upper="0.7854" effort="30" velocity="6"/>
  </joint>

  <joint name="neck_rot" type="revolute">
    <parent link="neck_lat_link"/>
    <child link="head"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0472" upper="1.0472" effort="30" velocity="6"/>
  </joint>

  <!-- left shoulder: flex (+ = arm forward/up) -> abd (+ = arm away from the body) -> rot (+ = internal rotation). -->
  <!-- The three axes intersect at the shoulder centre. Hinge ranges are the envelope needed to reach every -->
  <!-- orientation inside the swing-twist limit of the limb map (the anatomical limit lives there). -->
  <joint name="l_shoulder_flex" type="revolute">
    <parent link="chest"/>
    <child link="l_shoulder_flex_link"/>
    <origin xyz="0 0.18 0.3229" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.1416" upper="3.1416" effort="120" velocity="8"/>
  </joint>

  <joint name="l_shoulder_abd" type="revolute">
    <parent link="l_shoulder_flex_link"/>
    <child link="l_shoulder_abd_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.5708" upper="1.5708" effort="120" velocity="8"/>
  </joint>

  <joint name="l_shoulder_rot" type="revolute">
    <parent link="l_shoulder_abd_link"/>
    <child link="l_upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.1416" upper="3.1416" effort="80" velocity="8"/>
  </joint>

  <!-- left elbow: + = flexion, 0..145 deg (only flexion; Soucie et al. 2011 adult male means ~140-145 deg). -->
  <!-- Axis perpendicular to the upper arm, through the elbow centre. -->
  <joint name="l_elbow" type="revolute">
    <parent link="l_upper_arm"/>
    <child link="l_forearm"/>
    <origin xyz="0 0 -0.2832" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="2.5307" effort="80" velocity="8"/>
  </joint>

  <!-- left wrist group: forearm_twist (+ = pronation) about the forearm axis (elbow->wrist line), origin at the -->
  <!-- wrist centre; wrist_flex (+ = palmar flexion); wrist_dev (+ = radial deviation). All three axes intersect -->
  <!-- at the wrist centre. Hinge limits = AAOS ROM: pronation 80, supination 80, flexion 80, extension 70, -->
  <!-- radial deviation 20, ulnar deviation 30 deg. -->
  <joint name="l_forearm_twist" type="revolute">
    <parent link="l_forearm"/>
    <child link="l_forearm_twist_link"/>
    <origin xyz="0 0 -0.2703" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.3963" upper="1.3963" effort="20" velocity="10"/>
  </joint>

  <joint name="l_wrist_flex" type="revolute">
    <parent link="l_forearm_twist_link"/>
    <child link="l_wrist_flex_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-1.2217" upper="1.3963" effort="20" velocity="10"/>
  </joint>

  <joint name="l_wrist_dev" type="revolute">
    <parent link="l_wrist_flex_link"/>
    <child link="l_hand"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.5236" upper="0.3491" effort="20" velocity="10"/>
  </joint>

  <!-- left hip: flex (+ = thigh forward) -> abd (+ = thigh away from the midline) -> rot (+ = internal rotation). -->
  <!-- Axes intersect at the hip centre. Hinge ranges = envelope of the swing-twist limit in the limb map. -->
  <joint name="l_hip_flex" type="revolute">
    <parent link="pelvis"/>
    <child link="l_hip_flex_link"/>
    <origin xyz="0 0.085 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.6109" upper="2.1817" effort="250" velocity="8"/>
  </joint>

  <joint name="l_hip_abd" type="revolute">
    <parent link="l_hip_flex_link"/>
    <child link="l_hip_abd_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6109" upper="0.8727" effort="250" velocity="8"/>
  </joint>

  <joint name="l_hip_rot" type="revolute">
    <parent link="l_hip_abd_link"/>
    <child link="l_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.1345" upper="1.2217" effort="150" velocity="8"/>
  </joint>

  <!-- left knee: + = flexion (shank backward), 0..140 deg (Soucie et al. 2011 adult male means ~135-140 deg). -->
  <!-- Axis perpendicular to the thigh, through the knee centre. -->
  <joint name="l_knee" type="revolute">
    <parent link="l_thigh"/>
    <child link="l_shank"/>
    <origin xyz="0 0 -0.4244" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.4435" effort="250" velocity="10"/>
  </joint>

  <!-- left ankle: flex (+ = dorsiflexion, toes up) -> rot (+ = adduction, toes toward the midline) -> inv -->
  <!-- (+ = inversion, sole toward the midline). Axes intersect at the ankle centre, 0.08 m above the sole. -->
  <!-- Hinge ranges: a loose envelope (+-55 deg flexion, +-40 deg for the others); the anatomical limit is the swing-twist cone in the limb map (Euler angles of a 3-axis ankle do not bound its swing). -->
  <joint name="l_ankle_flex" type="revolute">
    <parent link="l_shank"/>
    <child link="l_ankle_flex_link"/>
    <origin xyz="0 0 -0.4362" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.9599" upper="0.9599" effort="150" velocity="8"/>
  </joint>

  <joint name="l_ankle_rot" type="revolute">
    <parent link="l_ankle_flex_link"/>
    <child link="l_ankle_rot_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-0.6981" upper="0.6981" effort="80" velocity="8"/>
  </joint>

  <joint name="l_ankle_inv" type="revolute">
    <parent link="l_ankle_rot_link"/>
    <child link="l_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.6981" upper="0.6981" effort="80" velocity="8"/>
  </joint>

  <!-- right shoulder: flex (+ = arm forward/up) -> abd (+ = arm away from the body) -> rot (+ = internal rotation). -->
  <!-- The three axes intersect at the shoulder centre. Hinge ranges are the envelope needed to reach every -->
  <!-- orientation inside the swing-twist limit of the limb map (the anatomical limit lives there). -->
  <joint name="r_shoulder_flex" type="revolute">
    <parent link="chest"/>
    <child link="r_shoulder_flex_link"/>
    <origin xyz="0 -0.18 0.3229" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.1416" upper="3.1416" effort="120" velocity="8"/>
  </joint>

  <joint name="r_shoulder_abd" type="revolute">
    <parent link="r_shoulder_flex_link"/>
    <child link="r_shoulder_abd_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-1.5708" upper="1.5708" effort="120" velocity="8"/>
  </joint>

  <joint name="r_shoulder_rot" type="revolute">
    <parent link="r_shoulder_abd_link"/>
    <child link="r_upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="80" velocity="8"/>
  </joint>

  <!-- right elbow: + = flexion, 0..145 deg (only flexion; Soucie et al. 2011 adult male means ~140-145 deg). -->
  <!-- Axis perpendicular to the upper arm, through the elbow centre. -->
  <joint name="r_elbow" type="revolute">
    <parent link="r_upper_arm"/>
    <child link="r_forearm"/>
    <origin xyz="0 0 -0.2832" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="2.5307" effort="80" velocity="8"/>
  </joint>

  <!-- right wrist group: forearm_twist (+ = pronation) about the forearm axis (elbow->wrist line), origin at the -->
  <!-- wrist centre; wrist_flex (+ = palmar flexion); wrist_dev (+ = radial deviation). All three axes intersect -->
  <!-- at the wrist centre. Hinge limits = AAOS ROM: pronation 80, supination 80, flexion 80, extension 70, -->
  <!-- radial deviation 20, ulnar deviation 30 deg. -->
  <joint name="r_forearm_twist" type="revolute">
    <parent link="r_forearm"/>
    <child link="r_forearm_twist_link"/>
    <origin xyz="0 0 -0.2703" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.3963" upper="1.3963" effort="20" velocity="10"/>
  </joint>

  <joint name="r_wrist_flex" type="revolute">
    <parent link="r_forearm_twist_link"/>
    <child link="r_wrist_flex_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.2217" upper="1.3963" effort="20" velocity="10"/>
  </joint>

  <joint name="r_wrist_dev" type="revolute">
    <parent link="r_wrist_flex_link"/>
    <child link="r_hand"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.5236" upper="0.3491" effort="20" velocity="10"/>
  </joint>

  <!-- right hip: flex (+ = thigh forward) -> abd (+ = thigh away from the midline) -> rot (+ = internal rotation). -->
  <!-- Axes intersect at the hip centre. Hinge ranges = envelope of the swing-twist limit in the limb map. -->
  <joint name="r_hip_flex" type="revolute">
    <parent link="pelvis"/>
    <child link="r_hip_flex_link"/>
    <origin xyz="0 -0.085 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.6109" upper="2.1817" effort="250" velocity="8"/>
  </joint>

  <joint name="r_hip_abd" type="revolute">
    <parent link="r_hip_flex_link"/>
    <child link="r_hip_abd_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.6109" upper="0.8727" effort="250" velocity="8"/>
  </joint>

  <joint name="r_hip_rot" type="revolute">
    <parent link="r_hip_abd_link"/>
    <child link="r_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.1345" upper="1.2217" effort="150" velocity="8"/>
  </joint>

  <!-- right knee: + = flexion (shank backward), 0..140 deg (Soucie et al. 2011 adult male means ~135-140 deg). -->
  <!-- Axis perpendicular to the thigh, through the knee centre. -->
  <joint name="r_knee" type="revolute">
    <parent link="r_thigh"/>
    <child link="r_shank"/>
    <origin xyz="0 0 -0.4244" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.4435" effort="250" velocity="10"/>
  </joint>

  <!-- right ankle: flex (+ = dorsiflexion, toes up) -> rot (+ = adduction, toes toward the midline) -> inv -->
  <!-- (+ = inversion, sole toward the midline). Axes intersect at the ankle centre, 0.08 m above the sole. -->
  <!-- Hinge ranges: a loose envelope (+-55 deg flexion, +-40 deg for the others); the anatomical limit is the swing-twist cone in the limb map (Euler angles of a 3-axis ankle do not bound its swing). -->
  <joint name="r_ankle_flex" type="revolute">
    <parent link="r_shank"/>
    <child link="r_ankle_flex_link"/>
    <origin xyz="0 0 -0.4362" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.9599" upper="0.9599" effort="150" velocity="8"/>
  </joint>

  <joint name="r_ankle_rot" type="revolute">
    <parent link="r_ankle_flex_link"/>
    <child link="r_ankle_rot_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.6981" upper="0.6981" effort="80" velocity="8"/>
  </joint>

  <joint name="r_ankle_inv" type="revolute">
    <parent link="r_ankle_rot_link"/>
    <child link="r_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6981" upper="0.6981" effort="80" velocity="8"/>
  </joint>
</robot>
