# An algorithmic singularity of a tool-axis task on a six-axis arm: example-robot-data's UR5
# (tasks/robots/ur5.urdf) holds tool0's y axis in the direction it starts with while its tool point
# moves along a line, the spin about that axis resolved by joint centering. The centred
# configuration stops being a minimum over the self-motion and G = 0 folds at t = 0.757 s: J is
# regular there (sigma_min 0.22) and J_e singular (checked with Pinocchio), so the plan stops
# (found by a search of random lines; on_singularity: stop).
name: ur5_fold
mechanism:
  urdf: robots/ur5.urdf
  tip: tool0
path:
  frame: axis
  axis: [0, 1, 0]                 # tool0's y axis; its direction: that of initial.joints
  segments:
    - line: {to: [-0.2353, 0.4859, 0.2012]}
      duration: 2.0
initial:
  joints: [0.3, -1.4, 1.6, -1.8, -1.57, 0.2]
redundancy:
  constraints:
    centred:
      optimal:
        criterion: {joint_centering: {}}
        goal: minimize
settings:
  rate: 50
  on_singularity: stop
