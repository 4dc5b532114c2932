mechanism:
  links: [1.0, 1.0, 1.0]
path:
  start: [2.0, 0.5]
redundancy:
  constraints:
    manip: {optimal: {criterion: {sin2: {}}, goal: maximize}}
settings:
  rate: 50
