# A Franka Panda keeps its hand's manipulability at its best (one spare freedom: a pose task on
# seven joints) while the hand moves out along a line, tilting 39 deg and turning 78 deg, and back.
# Left to itself, the optimum turns the flange (panda_joint7) past its limit 2.8973 rad at about
# t = 1.68 s (exit 3 with on_joint_limit: continue). With `hold`, the plan switches, where the
# branch reaches 2.8773 (the limit less settings.hold_margin), to a constraint that holds joint 7
# there, and back where the held arm meets the optimum again: both switches are events, every
# joint stays inside its limits, and the plan ends where it began (sample_runs/panda_hold.*).
name: panda_hold
mechanism:
  urdf: robots/panda.urdf
  tip: panda_hand_tcp
path:
  frame: pose
  start: [0.41, -0.13, 0.235]
  orientation: {rpy: [180 deg, 0, 0]}
  segments:
    - line: {to: [0.57, 0.13, 0.26]}
      orientation: {to: {rpy: [180 deg, -39 deg, -78 deg]}}
      duration: 2.0
    - line: {to: [0.41, -0.13, 0.235]}
      orientation: {to: {rpy: [180 deg, 0, 0]}}
      duration: 2.0
initial:
  auto: true
  guess: [0.0, 0.2, 0.0, -2.0, 0.0, 2.2, 0.785]
redundancy:
  constraints:
    manip:
      optimal:
        criterion: {manipulability: {}}
        goal: maximize
settings:
  rate: 50
  on_joint_limit: hold
