<?xml version="1.0"?>
<!-- A small arm written for plume: a turret on a fixed base (yaw about z), a shoulder
     and an elbow (pitch about y), a hand welded to the forearm by a fixed joint, a
     massless tool frame, and a one-finger gripper on a prismatic joint. Gravity is -z
     (URDF's convention). It exercises what plume imports: revolute, continuous,
     prismatic and fixed joints, <inertial> origins with rpy and off-diagonal inertia,
     <dynamics damping>, <limit lower upper> (simulated as stops) and <limit effort>
     (clamps tau). Fixed children are welded into their parent's inertia; velocity limits
     and friction are read and reported as not simulated; visuals are ignored. -->
<robot name="plume_arm">
  <link name="base_link">
    <inertial>
      <mass value="5.0"/>
      <inertia ixx="0.02" iyy="0.02" izz="0.03" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <geometry><cylinder radius="0.12" length="0.1"/></geometry>
    </visual>
  </link>

  <link name="turret">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.004" iyy="0.004" izz="0.003" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <link name="upper_arm">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0135" iyy="0.0135" izz="0.0006" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.2"/>
      <geometry><box size="0.06 0.06 0.4"/></geometry>
    </visual>
  </link>

  <link name="forearm">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0.4"/>
      <mass value="0.6"/>
      <inertia ixx="0.0046" iyy="0.0045" izz="0.0003" ixy="0.0001" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <link name="hand">
    <inertial>
      <origin xyz="0 0 0.04"/>
      <mass value="0.3"/>
      <inertia ixx="0.0002" iyy="0.0002" izz="0.0002" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <link name="tool0"/>

  <link name="finger">
    <inertial>
      <origin xyz="0 0 0.02"/>
      <mass value="0.05"/>
      <inertia ixx="0.00001" iyy="0.00001" izz="0.00001" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <joint name="base_yaw" type="revolute">
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="turret"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="20" velocity="2"/>
  </joint>

  <joint name="shoulder" type="revolute">
    <origin xyz="0 0 0.1" rpy="0 0.3 0"/>
    <parent link="turret"/>
    <child link="upper_arm"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="50" velocity="3"/>
  </joint>

  <joint name="elbow" type="continuous">
    <origin xyz="0 0 0.4"/>
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.05" friction="0.01"/>
  </joint>

  <joint name="wrist_mount" type="fixed">
    <origin xyz="0 0 0.3"/>
    <parent link="forearm"/>
    <child link="hand"/>
  </joint>

  <joint name="tool_frame" type="fixed">
    <origin xyz="0 0 0.1"/>
    <parent link="hand"/>
    <child link="tool0"/>
  </joint>

  <joint name="finger_slide" type="prismatic">
    <origin xyz="0 0 0.08"/>
    <parent link="hand"/>
    <child link="finger"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.04" effort="5" velocity="0.1"/>
  </joint>
</robot>
