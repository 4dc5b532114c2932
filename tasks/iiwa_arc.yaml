# A KUKA LBR iiwa 14's flange around a quarter circle about a vertical axis, its spare freedom
# (7 joints, a 3-D tip task: redundancy 4) at a maximum of the position manipulability det(J J^T)
# less a joint-centering term. The centering term is needed: the flange lies on joint 7's axis, so
# joint 7 moves no tip position and manipulability alone leaves that self-motion unresolved (J_e
# singular everywhere, refused as such).
name: iiwa_arc
mechanism:
  urdf: robots/iiwa14.urdf
  tip: iiwa_link_ee
path:
  frame: position
  start: [0.55, 0.0, 0.55]
  segments:
    - arc: {center: [0.0, 0.0, 0.55], axis: [0, 0, 1], angle: 90 deg}
      duration: 3.0
initial:
  auto: true
  guess: [0.3, 0.6, -0.4, -1.4, 0.5, 0.8, 0.2]
redundancy:
  constraints:
    dexterous:
      optimal:
        criterion:
          sum:
            - {weight: 1.0, manipulability: {}}
            - {weight: -0.01, joint_centering: {}}
        goal: maximize
settings:
  rate: 100
