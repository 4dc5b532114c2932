# Example 3.1's criterion (for the unit three-bar, manipulability as sin^2 theta2 + sin^2 theta3,
# maximized) while the tip goes 20 times around a circle. The extended Jacobian is a function of
# the tip position on its sheet, so the joints come back to the start after every lap; compare it
# with the pseudoinverse, which drifts lap after lap: xjac compare tasks/laps_ex3_1.yaml
name: laps_ex3_1
mechanism:
  links: [1.0, 1.0, 1.0]
path:
  start: [2.0, 0.5]
  profile: linear
  laps: 20
  segments:
    - {arc: {center: [1.5, 0.5], angle: 360 deg}, duration: 2.0}
initial:
  auto: true
  guess: [-0.8, 1.0, 1.0]            # the theta2 = theta3 branch
redundancy:
  method: extended_jacobian
  constraints:
    manip: {optimal: {criterion: {sin2: {}}, goal: maximize}}
  active: manip
settings:
  rate: 100
