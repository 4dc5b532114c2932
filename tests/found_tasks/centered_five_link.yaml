# Found by the reference property test (sums on four to six links): joint centering is not
# periodic, and the start solve wrapped its optimum off G = 0 (tests/resolve/test_planner.py).
name: centered
mechanism: {links: [0.3, 1.419, 1.298, 0.516, 0.443]}
path:
  start: [1.409151477348151, 0.7578206343769769]
  profile: linear
  segments:
    - {line: {to: [1.1805248157812278, 0.21531641675612598]}, duration: 2.0}
initial: {auto: true}
redundancy:
  constraints:
    c:
      optimal:
        goal: minimize
        criterion:
          sum:
            - {weight: 0.333, sin2: {}}
            - {weight: 0.18, joint_centering: {center: [0.581, -0.331, 0.203, 0.9, -0.0], width: [1, 1, 1, 1, 1]}}
settings: {rate: 25, on_singularity: stop}
