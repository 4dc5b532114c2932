# A Franka Panda carries its hand 23 cm along a straight line while turning it 29 deg, joint 5 held
# at 90 deg: a pose task (m = 6) on 7 joints whose one spare freedom the held joint takes. At 90 deg
# on joint 5 the wrist has a singular set of its own: where the flange axis (joint 7) comes to
# cross the forearm axis (joint 5), J loses a rank. The line is aimed through such a configuration
# (found by minimizing Pinocchio's sigma_min(J) over the joints: constructed, not met by chance) and
# runs on past it: the plan stops there, a kinematic singularity (fold) at t = 1.773 s.
name: panda_wrist
mechanism:
  urdf: robots/panda.urdf
  tip: panda_hand_tcp
path:
  frame: pose
  start: [0.528321, -0.059788, 0.115629]
  orientation: {quaternion: [0.837330, -0.486547, 0.173675, -0.178849]}
  segments:
    - line: {to: [0.713914, -0.168543, 0.380787]}
      duration: 3.0
      orientation: {to: {quaternion: [0.693426, -0.505976, 0.504715, -0.091711]}}
initial:
  joints: [0.000000, 0.300000, 0.000000, -2.353553, 1.570796, 3.010710, 0.300000]
redundancy:
  constraints:
    wrist:
      joint_held: {joint: 5, value: 90 deg}
settings:
  rate: 100

