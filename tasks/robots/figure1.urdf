<?xml version="1.0"?>
<!-- The arm of Baillieul's Figure 1, kinematics only: a 6R PUMA without offsets with one extra
     joint. Joint 1 turns about the vertical; joints 2, 3 and 4 have parallel horizontal axes (the
     planar triple: a three-bar of links 0.4, 0.4 and 0.4 m in the vertical plane the first joint
     chooses); joints 5, 6 and 7 form a spherical wrist at the end of the third bar. The tool point
     is 0.1 m along the last joint's axis; the frame wrist_center is where the wrist's axes meet. Written for xjac's examples and tests. -->
<robot name="figure1">
  <link name="base"/>
  <link name="turret"/>
  <link name="upper_arm"/>
  <link name="forearm"/>
  <link name="hand"/>
  <link name="wrist_1"/>
  <link name="wrist_2"/>
  <link name="wrist_3"/>
  <link name="tool"/>
  <link name="wrist_center"/>
  <joint name="j1" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="base"/>
    <child link="turret"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="100" velocity="2.0"/>
  </joint>
  <joint name="j2" type="revolute">
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <parent link="turret"/>
    <child link="upper_arm"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.2" upper="6.2" effort="100" velocity="2.0"/>
  </joint>
  <joint name="j3" type="revolute">
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.2" upper="6.2" effort="100" velocity="2.0"/>
  </joint>
  <joint name="j4" type="revolute">
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <parent link="forearm"/>
    <child link="hand"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.2" upper="6.2" effort="100" velocity="2.0"/>
  </joint>
  <joint name="j5" type="revolute">
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <parent link="hand"/>
    <child link="wrist_1"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.2" upper="6.2" effort="50" velocity="3.0"/>
  </joint>
  <joint name="j6" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="wrist_1"/>
    <child link="wrist_2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.2" upper="6.2" effort="50" velocity="3.0"/>
  </joint>
  <joint name="j7" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="wrist_2"/>
    <child link="wrist_3"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.2" upper="6.2" effort="50" velocity="3.0"/>
  </joint>
  <joint name="wrist_center_point" type="fixed">
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <parent link="hand"/>
    <child link="wrist_center"/>
  </joint>
  <joint name="tool_point" type="fixed">
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <parent link="wrist_3"/>
    <child link="tool"/>
  </joint>
</robot>
