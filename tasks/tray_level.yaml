# A four-link arm carries a tray: the tip follows a line while the last link stays level
# (orientation 0, the absolute angle theta1 + ... + theta4), then turns it by 30 degrees on a hold.
# The task is three-dimensional (x, y, orientation), so one degree of redundancy is left, and the
# extended Jacobian spends it on joint centering.
name: tray_level
mechanism:
  links: [1.0, 1.0, 0.8, 0.3]
path:
  start: [1.9, 0.6]
  orientation: 0 deg
  profile: min_jerk
  segments:
    - {line: {to: [1.1, 1.5]}, duration: 2.0, orientation: hold}
    - {hold: {}, duration: 1.0, orientation: {to: 30 deg}}
initial:
  auto: true
redundancy:
  method: extended_jacobian
  constraints:
    centered: {optimal: {criterion: {joint_centering: {}}, goal: minimize}}
  active: centered
settings:
  rate: 100
