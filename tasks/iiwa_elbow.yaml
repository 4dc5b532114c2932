# A KUKA iiwa 14 moves its flange along a short line with the tool pointing down (a pose: one
# spare freedom), the self-motion resolved by joint centering. The iiwa's limits are symmetric, so
# centering pulls joints 3, 4 and 5 towards 0: towards the straight elbow, where J itself loses
# rank. Found by a search of 40 random lines (4 met it): at t = 0.89 s the plan reaches the
# kinematic singularity (a fold, joints 3-5 at 0, sigma_min(J) 7e-6) and stops there, reported.
name: iiwa_elbow
mechanism:
  urdf: robots/iiwa14.urdf
  tip: iiwa_link_ee
path:
  frame: pose
  start: [0.652, 0.25, 0.601]
  orientation: {rpy: [180 deg, 0, 0]}
  segments:
    - line: {to: [0.683, 0.341, 0.649]}
      duration: 2.0
initial:
  auto: true
  guess: [0.0, 0.5, 0.0, -1.4, 0.0, 1.0, 0.0]
redundancy:
  constraints:
    centred:
      optimal:
        criterion: {joint_centering: {}}
        goal: minimize
settings:
  rate: 50
