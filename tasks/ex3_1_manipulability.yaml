# Example 3.1: maximize manipulability (for the unit three-bar, sin^2 theta2 + sin^2 theta3)
# while the tip follows a straight line. The optimum lies on the branch theta2 = theta3,
# so the joint_equality spelling gives the same trajectory.
name: ex3_1_manipulability
mechanism:
  links: [1.0, 1.0, 1.0]
path:
  start: [2.0, 0.5]
  profile: min_jerk
  segments:
    - {line: {to: [0.5, 2.0]}, duration: 2.0}
    - {hold: {}, duration: 0.25}
    - {arc: {center: [0.0, 0.0], angle: 0.6}, duration: 1.0}
initial:
  auto: true
  guess: [-0.8, 1.0, 1.0]            # the theta2 = theta3 branch (theta2 = -theta3 is a maximum too)
redundancy:
  method: extended_jacobian
  constraints:
    manip: {optimal: {criterion: {sin2: {}}, goal: maximize}}
    equal23: {joint_equality: {joints: [2, 3]}}
  active: manip
settings:
  rate: 200
  tolerance: 1.0e-9
  on_singularity: stop
  singularity_threshold: 1.0e-3
