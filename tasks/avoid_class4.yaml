# Avoidance of a class IV obstacle (beyond links 1 and 2: only link 3 can touch it) by the
# paper's criterion (Example 3.2): maximize the squared distance from the obstacle's centre to
# the line of link 3. The tip circles the obstacle at 0.08 from its edge; the extended Jacobian
# keeps link 3 normal to the line from the tip to the centre, so its clearance never drops below
# the tip's. The plain pseudoinverse from the same start (xjac plan --method pseudoinverse) keeps
# link 3 turned the way it started, and as the tip goes round, link 3 swings into the obstacle.
name: avoid_class4
mechanism:
  links: [1.0, 1.0, 1.0]
obstacles:
  - {name: post, center: [2.3, 0.0], radius: 0.2}
path:
  start: [2.16, 0.24249]
  profile: min_jerk
  segments:
    - {arc: {center: [2.3, 0.0], angle: -1.0471976}, duration: 3.0}
initial:
  auto: true
  guess: [0.654, -1.701, 1.57]
redundancy:
  constraints:
    avoid: {optimal: {criterion: {link_line_distance: {link: 3, point: [2.3, 0.0]}}, goal: maximize}}
  active: avoid
settings:
  rate: 50
