mechanism:
  links: [1.0, 1.0, 0.3]
path:
  start: [0.1, 0.0]
  segments:
    - {hold: {}, duration: 1.0}
redundancy:
  constraints:
    manip: {joint_equality: {joints: [2, 3]}}
settings:
  rate: 50
