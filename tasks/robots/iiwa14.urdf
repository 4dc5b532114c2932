<?xml version="1.0"?>
<!-- KUKA LBR iiwa 14 R820, kinematics only: joint origins, axes and limits as in iiwa_stack's iiwa14 description; no meshes, inertias or collision geometry -->
<robot name="iiwa14">
  <link name="iiwa_link_0"/>
  <link name="iiwa_link_1"/>
  <joint name="iiwa_joint_1" type="revolute">
    <origin xyz="0 0 0.1575" rpy="0 0 0"/>
    <parent link="iiwa_link_0"/>
    <child link="iiwa_link_1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96706" upper="2.96706" effort="87" velocity="1.4835"/>
  </joint>
  <link name="iiwa_link_2"/>
  <joint name="iiwa_joint_2" type="revolute">
    <origin xyz="0 0 0.2025" rpy="1.5707963267948966 0 3.141592653589793"/>
    <parent link="iiwa_link_1"/>
    <child link="iiwa_link_2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0944" upper="2.0944" effort="87" velocity="1.4835"/>
  </joint>
  <link name="iiwa_link_3"/>
  <joint name="iiwa_joint_3" type="revolute">
    <origin xyz="0 0.2045 0" rpy="1.5707963267948966 0 3.141592653589793"/>
    <parent link="iiwa_link_2"/>
    <child link="iiwa_link_3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96706" upper="2.96706" effort="87" velocity="1.7453"/>
  </joint>
  <link name="iiwa_link_4"/>
  <joint name="iiwa_joint_4" type="revolute">
    <origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/>
    <parent link="iiwa_link_3"/>
    <child link="iiwa_link_4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0944" upper="2.0944" effort="87" velocity="1.309"/>
  </joint>
  <link name="iiwa_link_5"/>
  <joint name="iiwa_joint_5" type="revolute">
    <origin xyz="0 0.1845 0" rpy="-1.5707963267948966 3.141592653589793 0"/>
    <parent link="iiwa_link_4"/>
    <child link="iiwa_link_5"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96706" upper="2.96706" effort="87" velocity="2.2689"/>
  </joint>
  <link name="iiwa_link_6"/>
  <joint name="iiwa_joint_6" type="revolute">
    <origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/>
    <parent link="iiwa_link_5"/>
    <child link="iiwa_link_6"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0944" upper="2.0944" effort="87" velocity="2.3562"/>
  </joint>
  <link name="iiwa_link_7"/>
  <joint name="iiwa_joint_7" type="revolute">
    <origin xyz="0 0.081 0" rpy="-1.5707963267948966 3.141592653589793 0"/>
    <parent link="iiwa_link_6"/>
    <child link="iiwa_link_7"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05433" upper="3.05433" effort="87" velocity="2.3562"/>
  </joint>
  <link name="iiwa_link_ee"/>
  <joint name="iiwa_joint_ee" type="fixed">
    <origin xyz="0 0 0.045" rpy="0 0 0"/>
    <parent link="iiwa_link_7"/>
    <child link="iiwa_link_ee"/>
  </joint>
</robot>
