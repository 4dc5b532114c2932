# A Franka Panda holds its gripper pointing straight down while its tool centre point moves along
# a line and then turns the gripper 45 deg about the vertical on a hold: a pose task (m = 6) on a
# 7-joint arm, one redundant freedom, resolved by joint centering (the URDF's limits).
name: panda_pose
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
settings:
  rate: 100
