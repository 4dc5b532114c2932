# Example 3.1's algorithmic singularity: on the branch theta2 = theta3 (unit links) the tip
# meets the base when theta2 = theta3 = 2 pi / 3, closing the chain into a triangle. J has full
# rank there, yet J_e is singular. The path takes the tip straight across the base.
name: ex3_1_closed_chain
mechanism:
  links: [1.0, 1.0, 1.0]
path:
  start: [0.5, 0.0]
  profile: linear
  segments:
    - {line: {to: [-0.5, 0.0]}, duration: 2.0}
initial:
  auto: true
  guess: [0.0, 2.0, 2.0]
redundancy:
  constraints:
    equal23: {joint_equality: {joints: [2, 3]}}
    manip: {optimal: {criterion: {sin2: {}}, goal: maximize}}
  active: equal23
settings:
  rate: 200
  on_singularity: stop
