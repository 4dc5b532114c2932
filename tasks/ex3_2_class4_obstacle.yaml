# Example 3.2: keep the third link as far as possible from the class IV obstacle at
# (xbar, 0) = (2.5, 0). Maximizing the squared distance from (xbar, 0) to the line of link 3
# puts (xbar, 0) on the line through the tip normal to link 3; both spellings are given and
# plan the same trajectory.
name: ex3_2_class4_obstacle
mechanism:
  links: [1.0, 1.0, 1.0]
obstacles:
  - {name: post, center: [2.5, 0.0], radius: 0.2}
path:
  start: [2.3, 0.4]
  profile: min_jerk
  segments:
    - {line: {to: [1.2, 1.6]}, duration: 3.0}
    - {hold: {}, duration: 0.5}
initial:
  auto: true
  guess: [-0.82, 1.58, -0.29]
redundancy:
  method: extended_jacobian
  constraints:
    avoid_post: {tip_normal_through: {point: [2.5, 0.0]}}
    far_from_post: {optimal: {criterion: {link_line_distance: {link: 3, point: [2.5, 0.0]}}, goal: maximize}}
  active: avoid_post
settings:
  rate: 100
  on_singularity: stop
