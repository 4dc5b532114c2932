<?xml version="1.0"?>
<robot name="random">
  <link name="l0"/>
  <link name="l1"/>
  <joint name="j1" type="revolute"><parent link="l0"/><child link="l1"/><origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/><axis xyz="0.0 0.025654784798130104 -0.366053399813714"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <link name="l2"/>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="-0.35982976308426384 0.47479023404937715 0.0" rpy="0.0 1.0893352462957102 1.113544107754084"/><axis xyz="0.0 0.38790087859659317 -0.4783884266790167"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <link name="l3"/>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.0 -0.1901832476312702 0.0" rpy="0.0 1.1160613297765618 -2.9979325979890548"/><axis xyz="0.0 0.0 -0.8913787412038419"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <link name="l4"/>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/><origin xyz="0.0 0.0 0.5983391989283898" rpy="0.0 -1.5618209407224188 0.0"/><axis xyz="0.0 -0.7452944128474743 0.0"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <link name="l5"/>
  <joint name="j5" type="revolute"><parent link="l4"/><child link="l5"/><origin xyz="-0.14565162425783929 -0.44162793600906425 0.494113768808372" rpy="1.170265974073864 -3.081783317756757 0.0"/><axis xyz="0.3101063781952982 0.13927257087893685 0.0"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <link name="l6"/>
  <joint name="j6" type="revolute"><parent link="l5"/><child link="l6"/><origin xyz="0.0 0.0 0.0" rpy="0.2 0.0 0.0"/><axis xyz="0.0 0.0 1.0"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <link name="l7"/>
  <joint name="j7" type="revolute"><parent link="l6"/><child link="l7"/><origin xyz="0.0 0.22572214506467314 -0.481199892072464" rpy="0.0 0.0 0.0"/><axis xyz="0.4888208646260159 0.0 0.0"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <link name="tip"/>
  <joint name="tip_joint" type="fixed"><parent link="l7"/><child link="tip"/><origin xyz="-0.4375066519074168 0.0 0.22767407097480907" rpy="0.1 -0.2 0.3"/></joint>
</robot>
