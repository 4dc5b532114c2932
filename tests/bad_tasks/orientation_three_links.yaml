name: orientation_three_links
mechanism:
  links: [1.0, 1.0, 1.0]
path:
  start: [2.0, 0.5]
  orientation: 0.2
  segments:
    - {line: {to: [1.5, 1.0]}, duration: 1.0}
initial: {auto: true}
redundancy:
  constraints:
    manip: {optimal: {criterion: {sin2: {}}}}
