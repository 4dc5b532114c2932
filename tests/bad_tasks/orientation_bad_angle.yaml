name: orientation_bad_angle
mechanism:
  links: [1.0, 1.0, 0.8, 0.3]
path:
  start: [1.9, 0.6]
  orientation: 0 deg
  segments:
    - {line: {to: [1.1, 1.5]}, duration: 1.0, orientation: {to: 30 degrees}}
initial: {auto: true}
redundancy:
  constraints:
    centered: {optimal: {criterion: {joint_centering: {}}, goal: minimize}}
