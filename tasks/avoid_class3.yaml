# Avoidance of a class III obstacle (beyond link 1, within reach of links 2 and 3). The extended
# Jacobian maximizes obstacle_clearance; the plain pseudoinverse from the same start
# (xjac plan --method pseudoinverse) runs a link into the obstacle.
name: avoid_class3
mechanism:
  links: [1.0, 1.0, 1.0]
obstacles:
  - {name: post, center: [1.5, 0.4], radius: 0.2}
path:
  start: [0.48, 1.9]
  profile: min_jerk
  segments:
    - {line: {to: [1.27, -0.76]}, duration: 3.0}
initial:
  auto: true
redundancy:
  constraints:
    avoid: {optimal: {criterion: {obstacle_clearance: {obstacle: post}}, goal: maximize}}
  active: avoid
settings:
  rate: 50
