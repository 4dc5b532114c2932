name: orientation_wrist_out_of_reach
mechanism:
  links: [1.0, 1.0, 0.8, 0.3]
path:
  start: [1.9, 0.6]
  orientation: 0 deg
  segments:
    - {line: {to: [2.9, 0.5]}, duration: 1.0, orientation: {to: 180 deg}}
initial: {auto: true}
redundancy:
  constraints:
    centered: {optimal: {criterion: {joint_centering: {}}, goal: minimize}}
