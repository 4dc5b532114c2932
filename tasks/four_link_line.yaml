# A four-link chain (n = 4, redundancy r = 2): two optimality conditions N^T grad g = 0 resolve
# the two spare freedoms while the tip follows a line and an arc.
name: four_link_line
mechanism:
  links: [1.0, 0.8, 0.6, 0.4]
path:
  start: [2.0, 0.6]
  profile: min_jerk
  segments:
    - {line: {to: [0.8, 1.6]}, duration: 2.0}
    - {arc: {center: [0.0, 0.0], angle: 0.8}, duration: 1.5}
initial:
  auto: true
redundancy:
  constraints:
    manip: {optimal: {criterion: {sin2: {}}, goal: maximize}}
  active: manip
settings:
  rate: 100
