# A Franka Panda's tool centre point around a horizontal circle, 10 laps, its four spare freedoms
# (7 joints, a 3-D tip task) at the joint-centering optimum. The extended Jacobian returns the
# joints to the start after every lap; xjac compare shows the pseudoinverse drifting.
name: panda_circle
mechanism:
  urdf: robots/panda.urdf
  tip: panda_hand_tcp
path:
  frame: position
  start: [0.55, 0.0, 0.35]
  profile: linear
  laps: 10
  segments:
    - arc: {center: [0.45, 0.0, 0.35], axis: [0, 0, 1], angle: 360 deg}
      duration: 2.0
initial:
  auto: true
  guess: [0.0, 0.2, 0.0, -2.0, 0.0, 2.2, 0.785]
redundancy:
  constraints:
    centred:
      optimal:
        criterion: {joint_centering: {}}
        goal: minimize
settings:
  rate: 100
