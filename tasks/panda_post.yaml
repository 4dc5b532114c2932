# A Franka Panda moves its tool point along a line past a vertical post (a solid cylinder), its
# links capsules of 4 cm radius. The spare freedom keeps the links' distance to the post's axis
# large (obstacle_clearance) while staying dexterous (manipulability), weighted in one sum.
name: panda_post
mechanism:
  urdf: robots/panda.urdf
  tip: panda_hand_tcp
  link_radius: 0.04
obstacles:
  - name: post
    cylinder: {center: [0.25, 0.0, 0.4], axis: [0, 0, 1], radius: 0.04, length: 0.8}
path:
  frame: position
  start: [0.55, -0.3, 0.25]
  segments:
    - line: {to: [0.55, 0.3, 0.25]}
      duration: 3.0
initial:
  auto: true
  guess: [-0.5, 0.3, 0.0, -2.0, 0.0, 2.2, 0.785]
redundancy:
  constraints:
    clear:
      optimal:
        criterion:
          sum:
            - {weight: 1.0, obstacle_clearance: {obstacle: post}}
            - {weight: 20.0, manipulability: {}}
            - {weight: -0.05, joint_centering: {}}
        goal: maximize
settings:
  rate: 100
  on_collision: continue
