mechanism:
  links: [2.0, 0.5, 0.5]
path:
  start: [2.0, 0.5]
  segments:
    - {line: {to: [0.2, 0.3]}, duration: 2.0}
redundancy:
  constraints:
    manip: {optimal: {criterion: {sin2: {}}, goal: maximize}}
settings:
  rate: 50
