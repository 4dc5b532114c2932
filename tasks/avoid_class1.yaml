# Avoidance of a class I obstacle (inside the circle link 1 sweeps: every link can hit it). The
# extended Jacobian maximizes obstacle_clearance; the plain pseudoinverse from the same start
# (xjac plan --method pseudoinverse) runs a link into it.
name: avoid_class1
mechanism:
  links: [1.0, 1.0, 1.0]
obstacles:
  - {name: post, center: [0.671, 0.389], radius: 0.101}
path:
  start: [-0.11, -0.02]
  profile: min_jerk
  segments:
    - {line: {to: [1.05, 1.02]}, duration: 3.0}
initial:
  auto: true
redundancy:
  constraints:
    avoid: {optimal: {criterion: {obstacle_clearance: {obstacle: post}}, goal: maximize}}
  active: avoid
settings:
  rate: 50
