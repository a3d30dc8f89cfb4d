<?xml version="1.0"?>
<!--
  UVIC-I AUV arm: the 5-DOF hydraulic underwater manipulator of Yang et al. 2020
  (Appl. Sci. 10, 1728), Table 1 and Section 4.

  Units: SI (m, kg, s, rad, N, N m); paper angles in degrees (angle_map only).
  Frames (all right-handed):
    base_link   the mount on the AUV hull; x forward, y port, z up. The AUV hovers
                (dynamic positioning), so base_link is the inertial (world) frame.
    neck_link   origin on the neck axis at the shoulder; the neck yaws about base z.
    upper_arm, forearm, wrist_link, claw_link
                origin at the joint that drives the link; x along the link
                towards the next joint; the pitch joints turn about -y, so a
                positive joint angle raises the link (its x axis towards +z).
    claw_tip    end of the claw, 0.48 m along claw_link x.

  Table 1 facts used: neck length 0 / 5.5 kg; a1 = 0.9 m / 2.0 kg; a2 = 0.6 m /
  1.5 kg; a3 = 0.4 m / 1.0 kg; claw a4 = 0.48 m / 1.0 kg.

  Assumptions (not in the paper):
  * Claw joint: roll of the claw about its own axis (claw_link x). The claw opening
    is not a degree of freedom of the dynamics; the paper's experiments hold the claw.
  * Inertia: each arm link is a thin-walled tube of outer radius 0.05 m with its
    Table 1 mass spread evenly, I_axial = m r^2, I_transverse = m r^2/2 + m L^2/12;
    the neck is a solid turret cylinder (r 0.15 m, height 0.16 m) about the neck axis.
  * Hydrodynamic envelope: a cylinder of radius 0.05 m over each link (the 0.15 m turret
    for the neck); it carries added mass and drag only.
  * Displaced volume: 0.8 m/rho for every moving link (sealed hydraulic cylinders and
    trim foam; the arm is near neutral but still sinks), centre of buoyancy at the
    centroid of the envelope. Buoyancy uses this volume, never the envelope.
  * Paper-angle map eta = sign*q + offset [deg]; joint limits chosen so that every
    angle of the paper's experiments is reachable. Deviations from Table 1:
      neck      Table 1 "0 to -180"  -> eta in [0, 180]   (sign dropped: the experiments
      shoulder  Table 1 "0 to -180"  -> eta in [0, 180]    use 8..140 and 60..165 deg)
      elbow     Table 1 "-30 to 180" -> kept
      wrist     Table 1 "90 to 270"  -> eta in [0, 270]   (step set 2 targets 10 deg and
                                                            set 1 starts at 60 deg)
      claw      Table 1 "0 to 180"   -> kept
    Zero of each map: neck eta = 90 looks straight ahead (base x); shoulder eta = 90
    holds the upper arm horizontal (0 down, 180 up); elbow and wrist eta = 180 is a
    straight joint, smaller angles bend the next link down.
  * Actuators: water-hydraulic valve-controlled cylinders; parameters are plausible
    values for such an arm, not identified from the real one (the actuator chain and
    every parameter: docs/actuator.md; the dynamics model: docs/model.md).
-->
<!--
  Written by uvms calibrate calibration/pool.toml (never edit by hand);
  revision 0d4bb9f5eaeb96e2543348de89f55e7f371edc06-dirty.
  Objective sum of squared log-ratio residuals 48.9953 over 36 published numbers (11 within +-30 %);
  1217 evaluations (1172 simulated), fit 23.6 min on 2 worker(s).
-->
<robot name="uvms_arm">

  <material name="hull_grey"><color rgba="0.55 0.57 0.60 1.0"/></material>
  <material name="neck_blue"><color rgba="0.10 0.25 0.65 1.0"/></material>
  <material name="upper_orange"><color rgba="0.95 0.50 0.05 1.0"/></material>
  <material name="fore_yellow"><color rgba="0.95 0.85 0.10 1.0"/></material>
  <material name="wrist_green"><color rgba="0.10 0.70 0.25 1.0"/></material>
  <material name="claw_red"><color rgba="0.85 0.10 0.10 1.0"/></material>

  <!-- ============================= links ============================= -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.155" rpy="0 0 0"/>
      <mass value="10.0"/>
      <inertia ixx="0.152" ixy="0" ixz="0" iyy="0.319" iyz="0" izz="0.433"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.155" rpy="0 0 0"/>
      <geometry><box size="0.60 0.40 0.15"/></geometry>
      <material name="hull_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.155" rpy="0 0 0"/>
      <geometry><box size="0.60 0.40 0.15"/></geometry>
    </collision>
  </link>

  <link name="neck_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="5.5"/>
      <inertia ixx="0.042625" ixy="0" ixz="0" iyy="0.042625" iyz="0" izz="0.061875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.15" length="0.16"/></geometry>
      <material name="neck_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.15" length="0.16"/></geometry>
    </collision>
  </link>

  <!-- URDF cylinders lie along their local z: rpy="0 pi/2 0" turns them onto link x. -->
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.45 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.1375" iyz="0" izz="0.1375"/>
    </inertial>
    <visual>
      <origin xyz="0.45 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.9"/></geometry>
      <material name="upper_orange"/>
    </visual>
    <collision>
      <origin xyz="0.45 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.9"/></geometry>
    </collision>
  </link>

  <link name="forearm">
    <inertial>
      <origin xyz="0.30 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.00375" ixy="0" ixz="0" iyy="0.046875" iyz="0" izz="0.046875"/>
    </inertial>
    <visual>
      <origin xyz="0.30 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.6"/></geometry>
      <material name="fore_yellow"/>
    </visual>
    <collision>
      <origin xyz="0.30 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.6"/></geometry>
    </collision>
  </link>

  <link name="wrist_link">
    <inertial>
      <origin xyz="0.20 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0025" ixy="0" ixz="0" iyy="0.0145833" iyz="0" izz="0.0145833"/>
    </inertial>
    <visual>
      <origin xyz="0.20 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.4"/></geometry>
      <material name="wrist_green"/>
    </visual>
    <collision>
      <origin xyz="0.20 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.4"/></geometry>
    </collision>
  </link>

  <link name="claw_link">
    <inertial>
      <origin xyz="0.24 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0025" ixy="0" ixz="0" iyy="0.02045" iyz="0" izz="0.02045"/>
    </inertial>
    <visual>
      <origin xyz="0.20 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.40"/></geometry>
      <material name="claw_red"/>
    </visual>
    <visual>
      <origin xyz="0.44 0.03 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.015 0.04"/></geometry>
      <material name="claw_red"/>
    </visual>
    <visual>
      <origin xyz="0.44 -0.03 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.015 0.04"/></geometry>
      <material name="claw_red"/>
    </visual>
    <collision>
      <origin xyz="0.24 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.48"/></geometry>
    </collision>
  </link>

  <link name="claw_tip"/>

  <!-- ============================= joints ============================ -->
  <!-- velocity limit = the valve's no-load speed K_v; effort limit = tau_max. -->
  <joint name="neck" type="revolute">
    <parent link="base_link"/>
    <child link="neck_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="30" velocity="0.5180331318592352"/>
  </joint>

  <joint name="shoulder" type="revolute">
    <parent link="neck_link"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="150" velocity="0.5999999999999999"/>
  </joint>

  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.9 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.6651914291880923" upper="0.0" effort="70" velocity="0.4370858740579133"/>
  </joint>

  <joint name="wrist" type="revolute">
    <parent link="forearm"/>
    <child link="wrist_link"/>
    <origin xyz="0.6 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="1.5707963267948966" effort="24" velocity="0.5999999999999999"/>
  </joint>

  <joint name="claw" type="revolute">
    <parent link="wrist_link"/>
    <child link="claw_link"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="1" velocity="1.0"/>
  </joint>

  <joint name="claw_tip_joint" type="fixed">
    <parent link="claw_link"/>
    <child link="claw_tip"/>
    <origin xyz="0.48 0 0" rpy="0 0 0"/>
  </joint>

  <!-- ================ underwater extension (parsed by uvms_dyn) ================ -->
  <!-- Pool of Section 4: fresh water, no current. Scenario files may add a current. -->
  <hydro_environment>
    <fluid density="1000.0" kinematic_viscosity="1.0e-6"/>
    <gravity value="9.81"/>
    <current frame="world" xyz="0 0 0"/>
  </hydro_environment>

  <!--
    Per link: <origin> is the hydro frame H in the link frame (H at the envelope
    centroid); <shape axis> names the H axis along the cylinder. Added mass and
    damping are positive numbers; added_mass model="strip": m11 axial (prolate
    spheroid k-factor, or a fraction of the link mass), m22 = m33 = ca*rho*pi*r^2*L,
    m44 = 0, m55 = m66 = ca*rho*pi*r^2*L^3/12, all about H. linear_damping: diagonal,
    in H, [N s/m x3, N m s/rad x3].
  -->
  <hydrodynamics link="neck_link">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <shape type="cylinder" radius="0.15" length="0.16" axis="z"/>
    <volume value="0.0044"/>
    <center_of_buoyancy frame="link" xyz="0 0 0"/>
    <added_mass frame="hydro" model="strip" ca="1.0" axial="spheroid"/>
    <drag model="strip" strips="4" cd_normal="1.1" cd_axial="0.9"/>
    <linear_damping frame="hydro">0.5 0.5 0.5 0.01 0.01 0.01</linear_damping>
  </hydrodynamics>

  <hydrodynamics link="upper_arm">
    <origin xyz="0.45 0 0" rpy="0 0 0"/>
    <shape type="cylinder" radius="0.05" length="0.9" axis="x"/>
    <volume value="0.0016"/>
    <center_of_buoyancy frame="link" xyz="0.45 0 0"/>
    <added_mass frame="hydro" model="strip" ca="1.0" axial="spheroid"/>
    <drag model="strip" strips="12" cd_normal="1.1" cd_axial="0.9"/>
    <linear_damping frame="hydro">0.5 0.5 0.5 0.01 0.01 0.01</linear_damping>
  </hydrodynamics>

  <hydrodynamics link="forearm">
    <origin xyz="0.30 0 0" rpy="0 0 0"/>
    <shape type="cylinder" radius="0.05" length="0.6" axis="x"/>
    <volume value="0.0012"/>
    <center_of_buoyancy frame="link" xyz="0.30 0 0"/>
    <added_mass frame="hydro" model="strip" ca="1.0" axial="spheroid"/>
    <drag model="strip" strips="12" cd_normal="1.1" cd_axial="0.9"/>
    <linear_damping frame="hydro">0.5 0.5 0.5 0.01 0.01 0.01</linear_damping>
  </hydrodynamics>

  <hydrodynamics link="wrist_link">
    <origin xyz="0.20 0 0" rpy="0 0 0"/>
    <shape type="cylinder" radius="0.05" length="0.4" axis="x"/>
    <volume value="0.0008"/>
    <center_of_buoyancy frame="link" xyz="0.20 0 0"/>
    <added_mass frame="hydro" model="strip" ca="1.0" axial="spheroid"/>
    <drag model="strip" strips="12" cd_normal="1.1" cd_axial="0.9"/>
    <linear_damping frame="hydro">0.5 0.5 0.5 0.01 0.01 0.01</linear_damping>
  </hydrodynamics>

  <hydrodynamics link="claw_link">
    <origin xyz="0.24 0 0" rpy="0 0 0"/>
    <shape type="cylinder" radius="0.05" length="0.48" axis="x"/>
    <volume value="0.0008"/>
    <center_of_buoyancy frame="link" xyz="0.24 0 0"/>
    <added_mass frame="hydro" model="strip" ca="1.0" axial="spheroid"/>
    <drag model="strip" strips="12" cd_normal="1.1" cd_axial="0.9"/>
    <linear_damping frame="hydro">0.5 0.5 0.5 0.01 0.01 0.01</linear_damping>
  </hydrodynamics>

  <!--
    Per joint: paper-angle map and hydraulic actuator (valve-controlled cylinder).
    voltage: saturation U_max [V], deadband U0 [V]; dead_time T_d [s]; spool lag T_s [s];
    valve: no-load speed K_v [rad/s] at full spool, pressure gain B_h [N m s/rad],
    torque clip tau_max [N m]; friction: viscous [N m s/rad], Coulomb [N m] smoothed
    over the velocity scale [rad/s].
    tau = clip(B_h (K_v x_v - qdot), +-tau_max) - viscous qdot - coulomb tanh(qdot/scale).
    Small-speed gain (paper eq. 3b) lambda = B_h K_v / (U_max - U0) [N m/V].
    Velocity scale 0.05 rad/s: with 0.01 the tanh slope (coulomb/scale) made the stiffest
    mode of the arm at rest reach -3800 1/s at some poses, beyond RK4's stability limit
    at the 1 ms plant step (|lambda h| < 2.785). The neck turret is wide (r 0.15 m) for the
    same reason: with the arm straight up or down the neck's yaw inertia is the turret's plus
    the tubes' own (no added mass in roll); with a 0.08 m turret it was 0.031 kg m^2 and
    B_h = 120 N m s/rad made a -4950 1/s mode, unstable for RK4 at 1.25 ms
    (tests/plant/test_stiffness.py). A weaker neck valve instead could not hold the extended arm
    against a 0.3 m/s current (scenarios/sine_current.toml).
  -->
  <joint_extension joint="neck">
    <angle_map sign="1" offset="90"/>
    <actuator model="valve">
      <voltage max="40.0" deadband="1.5212269920523627"/>
      <dead_time value="0.07432250633856755"/>
      <spool time_constant="0.03"/>
      <valve no_load_speed="0.5180331318592352" pressure_gain="120.0" torque_max="30.0"/>
      <friction viscous="1.0" coulomb="1.0" velocity_scale="0.002" stiction="5.638244722579278" stribeck_speed="0.01"/>
    </actuator>
  </joint_extension>

  <joint_extension joint="shoulder">
    <angle_map sign="1" offset="90"/>
    <actuator model="valve">
      <voltage max="40.0" deadband="0.9234168840534496"/>
      <dead_time value="0.0"/>
      <spool time_constant="0.03"/>
      <valve no_load_speed="0.5999999999999999" pressure_gain="600.0" torque_max="150.0"/>
      <friction viscous="5.0" coulomb="5.0" velocity_scale="0.002" stiction="7.947040424533199" stribeck_speed="0.01"/>
    </actuator>
  </joint_extension>

  <joint_extension joint="elbow">
    <angle_map sign="1" offset="180"/>
    <actuator model="valve">
      <voltage max="40.0" deadband="3.4171365580194033"/>
      <dead_time value="0.09542502409452362"/>
      <spool time_constant="0.03"/>
      <valve no_load_speed="0.4370858740579133" pressure_gain="280.0" torque_max="70.0"/>
      <friction viscous="3.0" coulomb="2.5" velocity_scale="0.002" stiction="1.3167497922927631" stribeck_speed="0.01"/>
    </actuator>
  </joint_extension>

  <joint_extension joint="wrist">
    <angle_map sign="1" offset="180"/>
    <actuator model="valve">
      <voltage max="40.0" deadband="3.7292437386314528"/>
      <dead_time value="0.27630245280969584"/>
      <spool time_constant="0.03"/>
      <valve no_load_speed="0.5999999999999999" pressure_gain="80.0" torque_max="24.0"/>
      <friction viscous="1.0" coulomb="0.8" velocity_scale="0.002" stiction="0.0" stribeck_speed="0.01"/>
    </actuator>
  </joint_extension>

  <joint_extension joint="claw">
    <angle_map sign="1" offset="90"/>
    <actuator model="valve">
      <voltage max="40.0" deadband="3.0"/>
      <dead_time value="0.05"/>
      <spool time_constant="0.03"/>
      <valve no_load_speed="1.0" pressure_gain="1.0" torque_max="1.0"/>
      <friction viscous="0.01" coulomb="0.03" velocity_scale="0.05"/>
    </actuator>
  </joint_extension>

</robot>
