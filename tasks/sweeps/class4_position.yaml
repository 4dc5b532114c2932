# Issue 15's example: the class IV obstacle of tasks/avoid_class4.yaml moved over a grid, the extended
# Jacobian (keeping the last link's line away from the obstacle's original centre) against the
# pseudoinverse: for which positions does each collide?
#   xjac sweep tasks/sweeps/class4_position.yaml -o sample_runs/sweep_class4_position.csv
name: sweep_class4_position
base: ../avoid_class4.yaml
axes:
  - {field: "obstacles[0].center[0]", grid: {start: 2.0, stop: 2.6, num: 7}}
  - {field: "obstacles[0].center[1]", grid: {start: -0.3, stop: 0.3, num: 7}}
  - {field: redundancy.method, values: [extended_jacobian, pseudoinverse]}
