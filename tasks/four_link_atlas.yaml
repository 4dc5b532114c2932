# The atlas beyond the three-bar: a unit four-link arm with two constraint equations,
# theta2 = theta3 and theta3 = theta4 (the arm bends evenly). G = 0 is two-dimensional (theta1 and
# the common bend alpha), and the tip distance is |sin 2 alpha / sin(alpha / 2)|: six preimages
# inside radius 1.0887 (a fold, the largest distance for alpha in (pi/2, pi)), two outside, the
# kinematic boundary at 4. This plan starts on the tightly curled branch (alpha near 2.2) inside the
# fold and moves out through it: `xjac atlas` predicts where, and `xjac plan` stops there at an
# algorithmic singularity (J has full rank; J_e does not).
name: four_link_atlas
mechanism:
  links: [1.0, 1.0, 1.0, 1.0]
path:
  start: [0.6, 0.3]
  profile: linear
  segments:
    - {line: {to: [1.4, 0.7]}, duration: 2.0}
initial:
  auto: true
  guess: [0.0, 2.2, 2.2, 2.2]
redundancy:
  method: extended_jacobian
  constraints:
    even:
      stack:
        - {joint_equality: {joints: [2, 3]}}
        - {joint_equality: {joints: [3, 4]}}
  active: even
settings:
  rate: 100
  on_singularity: stop
