# A sweep over a URDF task: the Panda's line (tasks/panda_line.yaml) by the extended Jacobian and
# by the pseudoinverse, at two rates. Each variant's log hashes the URDF beside the task.
#   xjac sweep tasks/sweeps/panda_line_methods.yaml -o sample_runs/sweep_panda_line_methods.csv
name: sweep_panda_line_methods
base: ../panda_line.yaml
axes:
  - {field: redundancy.method, values: [extended_jacobian, pseudoinverse]}
  - {field: settings.rate, values: [50, 100]}
