# The Figure 1 arm (tasks/robots/figure1.urdf) tracks a pose with all seven joints: the tool point
# on a line in a vertical plane, the tool held along the triple's axes. Six task coordinates, one
# spare freedom: the planar triple's, spent on the class III clearance of figure1_cylinder.yaml (the
# triple's links kept away from the cylinder's axis) while the wrist holds the orientation.
name: figure1_pose
mechanism:
  urdf: robots/figure1.urdf
  tip: tool
  link_radius: 0.02
obstacles:
  - name: bar
    cylinder: {center: [0.6, 0.0, 0.46], axis: [0, 1, 0], radius: 0.08, length: 0.6}
path:
  frame: pose
  start: [0.192, 0.1, 1.06]
  orientation: {quaternion: [0.70710678118654752, 0.70710678118654752, 0.0, 0.0]}
  profile: min_jerk
  segments:
    - line: {to: [0.508, 0.1, -0.004]}
      duration: 3.0
initial:
  auto: true
  guess: [0.0, -2.1, 0.55, 1.5, 1.5708, 1.5708, 1.6]
redundancy:
  constraints:
    avoid:
      optimal:
        criterion: {obstacle_clearance: {obstacle: bar, links: [3, 4]}}
        goal: maximize
settings:
  rate: 50
