# A Franka Panda draws a horizontal circle with its gripper held pointing straight down, 10 laps:
# a pose task (m = 6) on 7 joints, its one spare freedom at the maximum of the manipulability
# det(J J^T) of the tool point along the self-motion. J_e stays regular all the way round (no hit):
# the extended Jacobian returns the joints to the start after every lap; xjac compare shows the
# pseudoinverse drifting.
name: panda_circle
mechanism:
  urdf: robots/panda.urdf
  tip: panda_hand_tcp
path:
  frame: pose
  start: [0.55, 0.0, 0.35]
  orientation: {rpy: [180 deg, 0, 0]}
  profile: linear
  laps: 10
  segments:
    - arc: {center: [0.45, 0.0, 0.35], axis: [0, 0, 1], angle: 360 deg}
      duration: 2.0
      orientation: hold
initial:
  auto: true
  guess: [0.0, 0.2, 0.0, -2.0, 0.0, 2.2, 0.785]
redundancy:
  constraints:
    dexterous:
      optimal:
        criterion: {manipulability: {}}
        goal: maximize
settings:
  rate: 100
