<?xml version="1.0"?>
<!-- Planar precision hand of Gabiccini et al., sec. 9.1 (L = R = 1 m): joints j1..j4 about z at (0,0), (0,1) [finger 1] and (3,0), (3,1) [finger 2]; fingertip frames f1_tip (0.5, 1+sqrt3/2), f2_tip (2.5, 1+sqrt3/2) at q = 0. All link frames are parallel to the palm at q = 0. -->
<robot name="paper_precision">
  <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
  <material name="red"><color rgba="0.9 0.2 0.2 1"/></material>
  <material name="palm"><color rgba="0.3 0.3 0.35 1"/></material>
  <link name="palm">
    <visual>
      <origin xyz="1.5 -0.1 0" rpy="0 0 0"/>
      <geometry><box size="3.4 0.2 0.1"/></geometry>
      <material name="palm"/>
    </visual>
  </link>
  <joint name="j1" type="revolute">
    <parent link="palm"/>
    <child link="f1_link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1"/>
  </joint>
  <link name="f1_link1">
    <visual>
      <origin xyz="0 0.5 0" rpy="-1.57079632679 0 0"/>
      <geometry><cylinder radius="0.05" length="1"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="j2" type="revolute">
    <parent link="f1_link1"/>
    <child link="f1_link2"/>
    <origin xyz="0 1 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1"/>
  </joint>
  <link name="f1_link2">
    <visual>
      <origin xyz="0.25 0.433012701892 0" rpy="-1.57079632679 0 -0.523598775598"/>
      <geometry><cylinder radius="0.05" length="1"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="f1_tip_joint" type="fixed">
    <parent link="f1_link2"/>
    <child link="f1_tip"/>
    <origin xyz="0.5 0.866025403784 0" rpy="0 0 0"/>
  </joint>
  <link name="f1_tip">
    <visual>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="red"/>
    </visual>
    <collision><geometry><sphere radius="0"/></geometry></collision>  <!-- point tip: give a round tip in the config (link_geometry) -->
  </link>
  <joint name="j3" type="revolute">
    <parent link="palm"/>
    <child link="f2_link1"/>
    <origin xyz="3 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1"/>
  </joint>
  <link name="f2_link1">
    <visual>
      <origin xyz="0 0.5 0" rpy="-1.57079632679 0 0"/>
      <geometry><cylinder radius="0.05" length="1"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="j4" type="revolute">
    <parent link="f2_link1"/>
    <child link="f2_link2"/>
    <origin xyz="0 1 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1"/>
  </joint>
  <link name="f2_link2">
    <visual>
      <origin xyz="-0.25 0.433012701892 0" rpy="-1.57079632679 0 0.523598775598"/>
      <geometry><cylinder radius="0.05" length="1"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="f2_tip_joint" type="fixed">
    <parent link="f2_link2"/>
    <child link="f2_tip"/>
    <origin xyz="-0.5 0.866025403784 0" rpy="0 0 0"/>
  </joint>
  <link name="f2_tip">
    <visual>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="red"/>
    </visual>
    <collision><geometry><sphere radius="0"/></geometry></collision>  <!-- point tip: give a round tip in the config (link_geometry) -->
  </link>
</robot>
