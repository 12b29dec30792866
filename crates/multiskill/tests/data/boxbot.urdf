<?xml version="1.0"?>
<!-- A minimal test humanoid whose collision geometry is URDF primitives and meshes (no
     capsules): exercises the parry paths of collision and validity. Legs: hip + ankle pitch;
     arms: one shoulder roll joint. -->
<robot name="boxbot">
  <link name="pelvis">
    <inertial><origin xyz="0 0 0"/><mass value="10"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
    <collision><geometry><box size="0.2 0.3 0.1"/></geometry></collision>
  </link>

  <joint name="l_hip" type="revolute">
    <parent link="pelvis"/><child link="l_thigh"/>
    <origin xyz="0 0.1 -0.05"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="l_thigh">
    <inertial><origin xyz="0 0 -0.2"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 -0.2"/><geometry><cylinder radius="0.04" length="0.4"/></geometry></collision>
  </link>
  <joint name="l_ankle" type="revolute">
    <parent link="l_thigh"/><child link="l_foot"/>
    <origin xyz="0 0 -0.4"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="l_foot">
    <inertial><origin xyz="0.03 0 -0.02"/><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
    <collision><origin xyz="0.03 0 -0.02"/><geometry><box size="0.2 0.1 0.04"/></geometry></collision>
  </link>

  <joint name="r_hip" type="revolute">
    <parent link="pelvis"/><child link="r_thigh"/>
    <origin xyz="0 -0.1 -0.05"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="r_thigh">
    <inertial><origin xyz="0 0 -0.2"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 -0.2"/><geometry><cylinder radius="0.04" length="0.4"/></geometry></collision>
  </link>
  <joint name="r_ankle" type="revolute">
    <parent link="r_thigh"/><child link="r_foot"/>
    <origin xyz="0 0 -0.4"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="r_foot">
    <inertial><origin xyz="0.03 0 -0.02"/><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
    <collision><origin xyz="0.03 0 -0.02"/><geometry><box size="0.2 0.1 0.04"/></geometry></collision>
  </link>

  <joint name="l_shoulder" type="revolute">
    <parent link="pelvis"/><child link="l_arm"/>
    <origin xyz="0 0.2 0.05"/><axis xyz="1 0 0"/><limit lower="-1.5" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <link name="l_arm">
    <inertial><origin xyz="0 0 -0.15"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 -0.15"/><geometry><cylinder radius="0.03" length="0.3"/></geometry></collision>
  </link>
  <joint name="l_wrist_fixed" type="fixed">
    <parent link="l_arm"/><child link="l_hand"/><origin xyz="0 0 -0.33"/>
  </joint>
  <link name="l_hand">
    <collision><geometry><mesh filename="cube.stl" scale="0.5 0.5 0.5"/></geometry></collision>
  </link>

  <joint name="r_shoulder" type="revolute">
    <parent link="pelvis"/><child link="r_arm"/>
    <origin xyz="0 -0.2 0.05"/><axis xyz="1 0 0"/><limit lower="-1.5" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <link name="r_arm">
    <inertial><origin xyz="0 0 -0.15"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 -0.15"/><geometry><cylinder radius="0.03" length="0.3"/></geometry></collision>
  </link>
  <joint name="r_wrist_fixed" type="fixed">
    <parent link="r_arm"/><child link="r_hand"/><origin xyz="0 0 -0.33"/>
  </joint>
  <link name="r_hand">
    <collision><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
</robot>
