# A Franka Panda's tool centre point along a straight line, its spare freedom (7 joints, a 3-D
# tip task: redundancy 4) keeping the joints centred in their ranges (the URDF's limits).
name: panda_line
mechanism:
  urdf: robots/panda.urdf
  tip: panda_hand_tcp
path:
  frame: position
  segments:
    - line: {to: [0.45, 0.25, 0.35]}
      duration: 2.0
    - hold: {}
      duration: 0.5
initial:
  joints: [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785]
redundancy:
  constraints:
    centred:
      optimal:
        criterion: {joint_centering: {}}
        goal: minimize
settings:
  rate: 100
