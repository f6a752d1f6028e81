<?xml version="1.0"?>
<!-- A six-joint arm, UR5-like kinematics and masses, written the way
     third-party descriptions are: a world joint, massless frames
     (base_link, flange, tool0), package:// meshes with STL collision
     geometry, and no <transmission> elements. -->
<robot name="six_joint_arm">
  <link name="world"/>
  <joint name="world_joint" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="base_link">
  </link>
  <joint name="base_link-base_link_inertia" type="fixed">
    <parent link="base_link"/>
    <child link="base_link_inertia"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="base_link_inertia">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.00693333" ixy="0" ixz="0" iyy="0.00693333" iyz="0" izz="0.0072"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://six_joint_description/meshes/visual/base.obj"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://six_joint_description/meshes/collision/base.stl"/>
      </geometry>
    </collision>
  </link>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link_inertia"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.089159" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="150" velocity="3.15"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="3.7"/>
      <inertia ixx="0.0102675" ixy="0" ixz="0" iyy="0.0102675" iyz="0" izz="0.00666"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://six_joint_description/meshes/visual/shoulder.obj"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://six_joint_description/meshes/collision/shoulder.stl"/>
      </geometry>
    </collision>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0.13585 0" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="150" velocity="3.15"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="upper_arm_link">
    <inertial>
      <origin xyz="0 0 0.28" rpy="0 0 0"/>
      <mass value="8.393"/>
      <inertia ixx="0.132451" ixy="0" ixz="0" iyy="0.132451" iyz="0" izz="0.012237"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://six_joint_description/meshes/visual/upper_arm.obj"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://six_joint_description/meshes/collision/upper_arm.stl"/>
      </geometry>
    </collision>
  </link>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="0 -0.1197 0.425" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1416" upper="3.1416" effort="150" velocity="3.15"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="2.275"/>
      <inertia ixx="0.0300793" ixy="0" ixz="0" iyy="0.0300793" iyz="0" izz="0.00182"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://six_joint_description/meshes/visual/forearm.obj"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://six_joint_description/meshes/collision/forearm.stl"/>
      </geometry>
    </collision>
  </link>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="0 0 0.39225" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="28" velocity="3.15"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0 0.093 0" rpy="0 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.0019504" ixy="0" ixz="0" iyy="0.0019504" iyz="0" izz="0.0009752"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://six_joint_description/meshes/visual/wrist.obj"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://six_joint_description/meshes/collision/wrist.stl"/>
      </geometry>
    </collision>
  </link>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0.093 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="28" velocity="3.15"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0 0 0.09465" rpy="0 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.0019504" ixy="0" ixz="0" iyy="0.0019504" iyz="0" izz="0.0009752"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://six_joint_description/meshes/visual/wrist.obj"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://six_joint_description/meshes/collision/wrist.stl"/>
      </geometry>
    </collision>
  </link>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="28" velocity="3.15"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0 0.065 0" rpy="0 0 0"/>
      <mass value="0.1879"/>
      <inertia ixx="8.06248e-05" ixy="0" ixz="0" iyy="8.06248e-05" iyz="0" izz="0.000132117"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://six_joint_description/meshes/visual/wrist.obj"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://six_joint_description/meshes/collision/wrist.stl"/>
      </geometry>
    </collision>
  </link>
  <joint name="wrist_3-flange" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0.0823 0" rpy="0 0 1.5707963267948966"/>
  </joint>
  <link name="flange">
  </link>
  <joint name="flange-tool0" type="fixed">
    <parent link="flange"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/>
  </joint>
  <link name="tool0">
  </link>
</robot>
