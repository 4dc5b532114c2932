# Section 4's switching on a real arm: the Panda's gripper points down along the panda_pose line
# (a pose: one spare freedom) with its joints centred, and is to maximize manipulability from
# t = 0.5 s. The default policy waits for a meeting point, where both constraints hold, so the
# switch is smooth: it comes at t = 0.8777 s, the point `xjac meet --constraints centred,manip`
# finds on the centred plan.
name: panda_switch
mechanism:
  urdf: robots/panda.urdf
  tip: panda_hand_tcp
path:
  frame: pose
  start: [0.5, -0.15, 0.3]
  orientation: {rpy: [180 deg, 0, 0]}
  segments:
    - line: {to: [0.5, 0.15, 0.3]}
      duration: 2.0
    - hold: {}
      orientation: {to: {rpy: [180 deg, 0, 45 deg]}}
      duration: 1.0
initial:
  auto: true
  guess: [0.0, 0.2, 0.0, -2.0, 0.0, 2.2, 0.785]
redundancy:
  constraints:
    centred:
      optimal:
        criterion: {joint_centering: {}}
        goal: minimize
    manip:
      optimal:
        criterion: {manipulability: {}}
        goal: maximize
  active: centred
switching:
  - {from: centred, to: manip, when: {after: 0.5}}
settings:
  rate: 100
