# Section 4's warning: switching cannot always avoid singularities. The tip crosses the line
# through the base and (2.5, 0), then passes over the base. Whatever the switch policy:
#   refuse      stays on theta2 = theta3 and meets the closed chain at the base (algorithmic);
#   wait        switches where the two constraints meet, then avoid_post folds on the axis;
#   transition  blends into avoid_post, which folds where the tip crosses the axis.
# xjac reports the singularity each time instead of hiding it (try each switch_policy).
name: switch_singular
mechanism:
  links: [1.0, 1.0, 1.0]
obstacles:
  - {name: post, center: [2.5, 0.0], radius: 0.2}
path:
  start: [1.6, 0.9]
  profile: linear
  segments:
    - {line: {to: [1.6, -0.6]}, duration: 2.0}
    - {line: {to: [-0.8, 0.3]}, duration: 2.0}
initial:
  auto: true
redundancy:
  constraints:
    manip: {joint_equality: {joints: [2, 3]}}
    avoid_post: {tip_normal_through: {point: [2.5, 0.0]}}
  active: manip
switching:
  - {from: manip, to: avoid_post, when: {enter: {circle: {center: [2.5, 0.0], radius: 1.1}}}}
settings:
  rate: 100
  switch_policy: transition
  transition_duration: 0.3
