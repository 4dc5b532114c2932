mechanism:
  links: [1.0, 1.0, 1.0]
path:
  start: [2.0, 0.5]
  segments:
    - {line: {to: [0.5, 2.0]}, duration: 2.0}
redundancy:
  constraints:
    manip: {joint_equality: {joints: [2, 4]}}
settings:
  rate: 50
