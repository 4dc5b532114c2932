# Example 3.2's algorithmic singularities: where G = 0 and sin(theta2) = 0 hold together.
# Taking the tip across the line through the base and (xbar, 0) straightens links 1 and 2
# (theta2 = 0) on this branch: the branch folds back and cannot be followed further in time.
name: ex3_2_singular
mechanism:
  links: [1.0, 1.0, 1.0]
obstacles:
  - {name: post, center: [2.5, 0.0], radius: 0.2}
path:
  start: [1.6, -1.0]
  profile: min_jerk
  segments:
    - {line: {to: [1.6, 1.0]}, duration: 3.0}
initial:
  auto: true
  guess: [0.72, -2.19, 0.73]
redundancy:
  constraints:
    avoid_post: {tip_normal_through: {point: [2.5, 0.0]}}
  active: avoid_post
settings:
  rate: 100
  on_singularity: stop
