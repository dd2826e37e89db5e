<?xml version="1.0"?>
<!-- The thesis's 3-link planar robot (Fig. 6.1, 6.9): 3 equal links of 1/3 m summing to 1 m,
     uniform rods of 1 kg (centre of mass mid-link, I_zz = m l^2/12 about it, m l^2/3 about the joint).
     Joints turn about +z; gravity (not part of a URDF) acts along -y in osmc. -->
<robot name="planar3">
  <link name="base_link"/>
  <joint name="joint1" type="continuous">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.16666666666666666 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="0.0092592592592592587" iyz="0" izz="0.0092592592592592587"/>
    </inertial>
    <visual>
      <origin xyz="0.16666666666666666 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="0.33333333333333331"/></geometry>
    </visual>
  </link>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.33333333333333331 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.16666666666666666 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="0.0092592592592592587" iyz="0" izz="0.0092592592592592587"/>
    </inertial>
    <visual>
      <origin xyz="0.16666666666666666 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="0.33333333333333331"/></geometry>
    </visual>
  </link>
  <joint name="joint3" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.33333333333333331 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.16666666666666666 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="0.0092592592592592587" iyz="0" izz="0.0092592592592592587"/>
    </inertial>
    <visual>
      <origin xyz="0.16666666666666666 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="0.33333333333333331"/></geometry>
    </visual>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link3"/>
    <child link="tip"/>
    <origin xyz="0.33333333333333331 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
