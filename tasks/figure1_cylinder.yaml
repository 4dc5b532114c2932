# Baillieul's Figure 1 arm (tasks/robots/figure1.urdf: a 6R PUMA without offsets and one extra
# joint) moves its wrist centre past a solid cylinder lying across the plane of its planar triple
# (joints 2-4), the cylinder's axis parallel to theirs. As on the PUMA, the wrist (joints 5-7,
# meeting at the wrist centre) sets the tool's orientation apart from this: the task is the wrist
# centre's position, and its one spare freedom is the triple's.
#
# The cylinder cuts the triple's plane in the disk of the paper's class III example
# (tasks/avoid_class3.yaml) mirrored and scaled by 0.4, and the start is that example's start: the
# plan is that example's, joint for joint (tests/task/test_figure1.py checks it). The extended
# Jacobian keeps the triple's links away from the cylinder's axis; the pseudoinverse from the same
# start sweeps the forearm through it (xjac plan --method pseudoinverse: exit 3, the collision listed).
name: figure1_cylinder
mechanism:
  urdf: robots/figure1.urdf
  tip: wrist_center
obstacles:
  - name: bar
    cylinder: {center: [0.6, 0.0, 0.46], axis: [0, 1, 0], radius: 0.08, length: 0.6}
path:
  frame: position
  start: [0.192, 0.0, 1.06]
  profile: min_jerk
  segments:
    - line: {to: [0.508, 0.0, -0.004]}
      duration: 3.0
initial:
  joints: [0.0, -2.118783159799208, 0.5500350478481186, 1.5223043699256609]
redundancy:
  constraints:
    avoid:
      optimal:
        criterion: {obstacle_clearance: {obstacle: bar, links: [3, 4]}}
        goal: maximize
settings:
  rate: 50
