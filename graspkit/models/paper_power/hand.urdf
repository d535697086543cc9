<?xml version="1.0"?>
<!-- Planar spider power hand of Gabiccini et al., sec. 9.2 (L = 1 m): joints j1..j4 about z at (0,0), (0,1), (1,1), (-0.5,2.5) [finger 1] and j5..j8 at (3,0), (3,1), (2,1), (3.5,2.5) [finger 2]; contact frames c1 (0.5,1.5) on f1_link3, c2 (0.5,3.5) on f1_link4, c3 (2.5,1.5) on f2_link3, c4 (2.5,3.5) on f2_link4, at q = 0. All link frames are parallel to the palm at q = 0. -->
<robot name="paper_power">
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
      <origin xyz="0.5 0 0" rpy="-1.57079632679 0 -1.57079632679"/>
      <geometry><cylinder radius="0.05" length="1"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="j3" type="revolute">
    <parent link="f1_link2"/>
    <child link="f1_link3"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1"/>
  </joint>
  <link name="f1_link3">
    <visual>
      <origin xyz="-0.75 0.75 0" rpy="-1.57079632679 0 0.785398163397"/>
      <geometry><cylinder radius="0.05" length="2.12132034356"/></geometry>
      <material name="grey"/>
    </visual>
    <visual>
      <origin xyz="-0.25 0.25 0" rpy="-1.57079632679 0 0.785398163397"/>
      <geometry><cylinder radius="0.05" length="0.707106781187"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="j4" type="revolute">
    <parent link="f1_link3"/>
    <child link="f1_link4"/>
    <origin xyz="-1.5 1.5 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1"/>
  </joint>
  <link name="f1_link4">
    <visual>
      <origin xyz="0.5 0.5 0" rpy="-1.57079632679 0 -0.785398163397"/>
      <geometry><cylinder radius="0.05" length="1.41421356237"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="c1_joint" type="fixed">
    <parent link="f1_link3"/>
    <child link="c1"/>
    <origin xyz="-0.5 0.5 0" rpy="0 0 0"/>
  </joint>
  <link name="c1">
    <visual>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="red"/>
    </visual>
    <collision><geometry><sphere radius="0"/></geometry></collision>  <!-- point tip: give a round tip in the config (link_geometry) -->
  </link>
  <joint name="c2_joint" type="fixed">
    <parent link="f1_link4"/>
    <child link="c2"/>
    <origin xyz="1 1 0" rpy="0 0 0"/>
  </joint>
  <link name="c2">
    <visual>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="red"/>
    </visual>
    <collision><geometry><sphere radius="0"/></geometry></collision>  <!-- point tip: give a round tip in the config (link_geometry) -->
  </link>
  <joint name="j5" type="revolute">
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
  <joint name="j6" type="revolute">
    <parent link="f2_link1"/>
    <child link="f2_link2"/>
    <origin xyz="0 1 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1"/>
  </joint>
  <link name="f2_link2">
    <visual>
      <origin xyz="-0.5 0 0" rpy="-1.57079632679 0 1.57079632679"/>
      <geometry><cylinder radius="0.05" length="1"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="j7" type="revolute">
    <parent link="f2_link2"/>
    <child link="f2_link3"/>
    <origin xyz="-1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1"/>
  </joint>
  <link name="f2_link3">
    <visual>
      <origin xyz="0.75 0.75 0" rpy="-1.57079632679 0 -0.785398163397"/>
      <geometry><cylinder radius="0.05" length="2.12132034356"/></geometry>
      <material name="grey"/>
    </visual>
    <visual>
      <origin xyz="0.25 0.25 0" rpy="-1.57079632679 0 -0.785398163397"/>
      <geometry><cylinder radius="0.05" length="0.707106781187"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="j8" type="revolute">
    <parent link="f2_link3"/>
    <child link="f2_link4"/>
    <origin xyz="1.5 1.5 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="1"/>
  </joint>
  <link name="f2_link4">
    <visual>
      <origin xyz="-0.5 0.5 0" rpy="-1.57079632679 0 0.785398163397"/>
      <geometry><cylinder radius="0.05" length="1.41421356237"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="c3_joint" type="fixed">
    <parent link="f2_link3"/>
    <child link="c3"/>
    <origin xyz="0.5 0.5 0" rpy="0 0 0"/>
  </joint>
  <link name="c3">
    <visual>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="red"/>
    </visual>
    <collision><geometry><sphere radius="0"/></geometry></collision>  <!-- point tip: give a round tip in the config (link_geometry) -->
  </link>
  <joint name="c4_joint" type="fixed">
    <parent link="f2_link4"/>
    <child link="c4"/>
    <origin xyz="-1 1 0" rpy="0 0 0"/>
  </joint>
  <link name="c4">
    <visual>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="red"/>
    </visual>
    <collision><geometry><sphere radius="0"/></geometry></collision>  <!-- point tip: give a round tip in the config (link_geometry) -->
  </link>
</robot>
