# switch_avoid_then_manip under joint limits a real arm has (issue 13): planned as is, it reaches 7.2 rad/s
# and 59.5 rad/s^2 on joint 3; `timing` re-times the same joint path to the fastest timing within
# 2 rad/s and 8 rad/s^2 (TOPP-RA), holding the tip on its path and G as planned.
# Section 4: avoid the obstacle near it (Example 3.2's constraint), keep the manipulability
# optimum theta2 = theta3 (Example 3.1) away from it. The rules fire on leaving and entering
# circles around the obstacle; with switch_policy: wait each switch is taken where the trajectory
# meets the other constraint, so both hold at the switch and the joints never jump. On the way
# back the manip trajectory never meets avoid_post = 0, so that rule uses a transition: the
# constraint is blended from one to the other over settings.transition_duration.
name: switch_timed
mechanism:
  links: [1.0, 1.0, 1.0]
obstacles:
  - {name: post, center: [2.6, 0.0], radius: 0.3}
path:
  start: [2.1, 1.0]
  profile: min_jerk
  segments:
    - {line: {to: [0.5, 2.6]}, duration: 3.0}
    - {line: {to: [2.1, 1.0]}, duration: 3.0}
initial:
  auto: true
  sheet: B
redundancy:
  constraints:
    avoid_post: {tip_normal_through: {point: [2.6, 0.0]}}
    manip: {joint_equality: {joints: [2, 3]}}
  active: avoid_post
switching:
  - {from: avoid_post, to: manip, when: {leave: {circle: {center: [2.6, 0.0], radius: 1.5}}}}
  - {from: manip, to: avoid_post, when: {enter: {circle: {center: [2.6, 0.0], radius: 2.2}}}, policy: transition}
settings:
  rate: 100
  switch_policy: wait
timing:
  max_joint_velocity: 2.0
  max_joint_acceleration: 8.0
