# Figure 6: where the constraint of Example 3.1 (theta2 = theta3, unit links) and that of
# Example 3.2 (tip normal through (xbar, 0)) hold together. With xbar = 3 (the reach) the set is
# one closed curve in joint space, in eight smooth segments; `xjac meet` traces it:
#   xjac meet tasks/fig6_meeting.yaml --constraints equal23,normal --plot fig6.png
# (xbar < 3 gives six segments; xbar > 3 splits it into two mirror-image curves of four each.)
name: fig6_meeting
mechanism:
  links: [1.0, 1.0, 1.0]
path:
  start: [2.0, 0.5]
  segments:
    - {line: {to: [1.5, 1.2]}, duration: 2.0}
initial:
  auto: true
redundancy:
  constraints:
    equal23: {joint_equality: {joints: [2, 3]}}
    normal: {tip_normal_through: {point: [3.0, 0.0]}}
  active: equal23
settings:
  rate: 50
