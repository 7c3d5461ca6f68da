<?xml version="1.0"?>
<!-- The project's 3-link arm (robot::Planar3 with Planar3Params::default): a COMAU SMART3-S2
     constrained to a vertical plane, representative parameters (docs/plant.md).
     The plane is x-z of base_link, gravity along -z; the joint axes are -y, so that q1 is the
     angle of link 1 from the horizontal x axis towards +z, as in Planar3. Link i lies along the
     x axis of its frame, centre of mass at mid-link, inertia m l^2/12 about the joint axis.
     Rotor inertias and gear ratios are in smart3_planar.toml; friction and torque limits here. -->
<robot name="smart3_planar">
  <link name="base_link"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.325 0 0" rpy="0 0 0"/>
      <mass value="30.0"/>
      <inertia ixx="0.0375" ixy="0" ixz="0" iyy="1.05625" iyz="0" izz="1.05625"/>
    </inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="1825" velocity="3"/>
    <dynamics damping="30" friction="10"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.33 0 0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.025" ixy="0" ixz="0" iyy="0.726" iyz="0" izz="0.726"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.65 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="528" velocity="3"/>
    <dynamics damping="10" friction="5"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.00625" ixy="0" ixz="0" iyy="0.016666666666666666" iyz="0" izz="0.016666666666666666"/>
    </inertial>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.66 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="71" velocity="3"/>
    <dynamics damping="1" friction="0.5"/>
  </joint>
  <joint name="flange" type="fixed">
    <parent link="link3"/>
    <child link="tool0"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool0"/>
</robot>
