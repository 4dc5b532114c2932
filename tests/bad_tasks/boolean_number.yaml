mechanism:
  links: [1.0, 1.0, 1.0]
obstacles:
  - {name: post, center: [2.3, 0.0], radius: true}
path:
  start: [2.16, 0.24249]
  segments:
    - {arc: {center: [2.3, 0.0], angle: -1.0471976}, duration: 3.0}
redundancy:
  constraints:
    manip: {optimal: {criterion: {sin2: {}}, goal: maximize}}
