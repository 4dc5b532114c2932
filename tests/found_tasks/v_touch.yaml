# Found by a search of arcs passing just inside the outer reach: the arm passes straight at
# u = 0.5, sigma_min(J) has a V-shaped minimum there (tests/resolve/test_continuation.py).
name: edge
mechanism: {links: [0.448, 0.567, 0.85, 1.017]}
path:
  start: [-1.7131672685676131, -2.1575481775042156]
  profile: linear
  segments:
    - {arc: {center: [-0.6462259224784543, -1.4882750034128744], angle: 1.201821682695156}, duration: 2.0}
initial: {auto: true}
redundancy:
  constraints:
    c:
      optimal:
        goal: minimize
        criterion:
          sum:
            - {weight: 0.5, sin2: {}}
            - {weight: 0.2, joint_centering: {center: [0.807, 0.734, 0.588, -0.895], width: [1, 1, 1, 1]}}
settings: {rate: 25, on_singularity: continue}
