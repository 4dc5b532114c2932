mechanism:
  links: [1.0, 1.0, 1.0]
path:
  start: [2.0, 0.5]
  segments:
    - {line: {to: [0.5, 2.0]}, duration: 2.0}
redundancy:
  constraints:
    manip: {optimal: {criterion: {sin2: {}}, goal: maximize}}
switching:
  - {from: manip, to: avoid, when: {after: 1.0}}
settings:
  rate: 50
