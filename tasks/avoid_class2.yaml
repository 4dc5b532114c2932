# Avoidance of a class II obstacle (it straddles the circle link 1 sweeps, so every link can hit
# it). The extended Jacobian maximizes obstacle_clearance; the plain pseudoinverse from the same
# start (xjac plan --method pseudoinverse) sweeps a link through the obstacle.
name: avoid_class2
mechanism:
  links: [1.0, 1.0, 1.0]
obstacles:
  - {name: post, center: [1.0, 0.0], radius: 0.2}
path:
  start: [-0.19, -2.28]
  profile: min_jerk
  segments:
    - {line: {to: [0.74, 0.65]}, duration: 3.0}
initial:
  auto: true
redundancy:
  constraints:
    avoid: {optimal: {criterion: {obstacle_clearance: {obstacle: post}}, goal: maximize}}
  active: avoid
settings:
  rate: 50
