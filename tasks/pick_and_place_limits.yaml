# Pick and place with joint limits on the elbows ([-60, 100] deg). The criterion is sin2 (the paper's
# manipulability stand-in) minus a small joint_limit_margin barrier: the arm stays inside its limits
# at every sample. With sin2 alone it leaves them (tests/redundancy/test_sum_criterion.py).
name: pick_and_place_limits
mechanism:
  links: [1.0, 1.0, 1.0]
  joint_limits: [["-180 deg", "180 deg"], ["-60 deg", "100 deg"], ["-60 deg", "100 deg"]]
path:
  start: [2.2, 0.6]
  segments:
    - {line: {to: [0.9, -1.4]}, duration: 2.0}
    - {hold: {}, duration: 0.5}
    - {line: {to: [2.2, 0.6]}, duration: 2.0}
initial:
  auto: true
redundancy:
  constraints:
    manip: {optimal: {criterion: {sum: [{weight: 1.0, sin2: {}}, {weight: -0.1, joint_limit_margin: {}}]}, goal: maximize}}
settings:
  rate: 200
