<?xml version="1.0"?>
<!--
  mixed_arm: a 5-DOF test arm with every joint type the loader accepts, and no underwater
  extension elements (its hydrodynamics come from the collision geometry, its actuators
  from the effort and velocity limits: uvms_dyn/plant/envelope.py, uvms_dyn/plant/urdf.py).

    turret      continuous, yaw about base z (no limits: an unbounded revolute joint)
    slide       prismatic, the mast rises along z by 0 to 0.3 m
    shoulder    revolute, pitch about the mast's y
    elbow       revolute, pitch
    wrist       continuous, roll about the forearm's x
    gripper_mount, tool_frame_joint, camera_joint
                fixed: a gripper with mass (merged into the wrist body), a tool frame
                without <inertial> and a camera frame with a zero <inertial> (massless
                frames, as vendors' URDFs have them)

  Units SI. Inertias of solid cylinders and boxes of the collision shapes' size, about the
  centre of mass: cylinder m r^2/2 about its axis, m (3 r^2 + L^2)/12 across; box
  m (b^2 + c^2)/12 about the axis along a.
-->
<robot name="mixed_arm">

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 -0.05"/>
      <mass value="10.0"/>
      <inertia ixx="0.0833" ixy="0" ixz="0" iyy="0.0833" iyz="0" izz="0.1500"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.05"/>
      <geometry><box size="0.30 0.30 0.10"/></geometry>
    </collision>
  </link>

  <!-- solid cylinder r 0.12 m, height 0.12 m, 3 kg -->
  <link name="turret_link">
    <inertial>
      <origin xyz="0 0 0.06"/>
      <mass value="3.0"/>
      <inertia ixx="0.0144" ixy="0" ixz="0" iyy="0.0144" iyz="0" izz="0.0216"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.06"/>
      <geometry><cylinder radius="0.12" length="0.12"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.06"/>
      <geometry><cylinder radius="0.12" length="0.12"/></geometry>
    </collision>
  </link>

  <!-- box 0.08 x 0.08 x 0.5 m along z, 2 kg -->
  <link name="mast">
    <inertial>
      <origin xyz="0 0 0.25"/>
      <mass value="2.0"/>
      <inertia ixx="0.0427333" ixy="0" ixz="0" iyy="0.0427333" iyz="0" izz="0.0021333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.25"/>
      <geometry><box size="0.08 0.08 0.5"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.25"/>
      <geometry><box size="0.08 0.08 0.5"/></geometry>
    </collision>
  </link>

  <!-- massless frame with a zero <inertial>, fixed to the mast -->
  <link name="camera_frame">
    <inertial>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <!-- URDF cylinders lie along their local z: rpy="0 pi/2 0" turns them onto link x. -->
  <!-- cylinder r 0.05 m, L 0.6 m along x, 2 kg -->
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.3 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0025" ixy="0" ixz="0" iyy="0.06125" iyz="0" izz="0.06125"/>
    </inertial>
    <visual>
      <origin xyz="0.3 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.6"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.3 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.6"/></geometry>
    </collision>
  </link>

  <!-- cylinder r 0.04 m, L 0.5 m along x, 1.2 kg -->
  <link name="forearm">
    <inertial>
      <origin xyz="0.25 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00096" ixy="0" ixz="0" iyy="0.02548" iyz="0" izz="0.02548"/>
    </inertial>
    <visual>
      <origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.5"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.5"/></geometry>
    </collision>
  </link>

  <!-- cylinder r 0.04 m, L 0.1 m along x, 0.4 kg -->
  <link name="wrist_link">
    <inertial>
      <origin xyz="0.05 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.00032" ixy="0" ixz="0" iyy="0.00049333" iyz="0" izz="0.00049333"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.1"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.1"/></geometry>
    </collision>
  </link>

  <!-- box 0.10 x 0.08 x 0.04 m along x, 0.5 kg, on a fixed joint: merged into the wrist -->
  <link name="gripper">
    <inertial>
      <origin xyz="0.05 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00033333" ixy="0" ixz="0" iyy="0.00048333" iyz="0" izz="0.00068333"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0"/>
      <geometry><box size="0.10 0.08 0.04"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.05 0 0"/>
      <geometry><box size="0.10 0.08 0.04"/></geometry>
    </collision>
  </link>

  <!-- massless frame without <inertial> -->
  <link name="tool_frame"/>

  <joint name="turret" type="continuous">
    <parent link="base_link"/>
    <child link="turret_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="40" velocity="0.5"/>
  </joint>

  <joint name="slide" type="prismatic">
    <parent link="turret_link"/>
    <child link="mast"/>
    <origin xyz="0 0 0.12"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.3" effort="300" velocity="0.2"/>
  </joint>

  <joint name="camera_joint" type="fixed">
    <parent link="mast"/>
    <child link="camera_frame"/>
    <origin xyz="0.05 0 0.45" rpy="0 0.5 0"/>
  </joint>

  <joint name="shoulder" type="revolute">
    <parent link="mast"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0.5"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5" upper="1.5" effort="120" velocity="0.5"/>
  </joint>

  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.6 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.5" upper="0.2" effort="60" velocity="0.5"/>
  </joint>

  <joint name="wrist" type="continuous">
    <parent link="forearm"/>
    <child link="wrist_link"/>
    <origin xyz="0.5 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="10" velocity="1.0"/>
  </joint>

  <joint name="gripper_mount" type="fixed">
    <parent link="wrist_link"/>
    <child link="gripper"/>
    <origin xyz="0.1 0 0"/>
  </joint>

  <joint name="tool_frame_joint" type="fixed">
    <parent link="gripper"/>
    <child link="tool_frame"/>
    <origin xyz="0.1 0 0"/>
  </joint>

</robot>
