<?xml version="1.0"?>
<robot name="random">
  <link name="l0"/>
  <link name="l1"/>
  <joint name="j1" type="revolute"><parent link="l0"/><child link="l1"/><origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/><axis xyz="0.0 0.0 1.0"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <link name="l2"/>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/><axis xyz="0.0 0.0 1.0"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <link name="l3"/>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/><axis xyz="0.0 0.0 1.0"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <link name="l4"/>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/><origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/><axis xyz="0.0 0.0 1.0"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <link name="l5"/>
  <joint name="j5" type="prismatic"><parent link="l4"/><child link="l5"/><origin xyz="0.0 0.0 0.0" rpy="0.0 1.0 0.0"/><axis xyz="0.0 0.0 1.0"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <link name="l6"/>
  <joint name="j6" type="revolute"><parent link="l5"/><child link="l6"/><origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/><axis xyz="0.0 0.0 1.0"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <link name="l7"/>
  <joint name="j7" type="revolute"><parent link="l6"/><child link="l7"/><origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/><axis xyz="0.0 0.0 1.0"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <link name="tip"/>
  <joint name="tip_joint" type="fixed"><parent link="l7"/><child link="tip"/><origin xyz="0.0 0.5 0.0" rpy="0.1 -0.2 0.3"/></joint>
</robot>
