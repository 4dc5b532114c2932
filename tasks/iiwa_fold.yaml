# A KUKA iiwa 14 carries its flange along a line while turning it (a pose: one spare freedom), the
# self-motion resolved by joint centering. Along the way the centred configuration stops being a
# minimum of the criterion over the self-motion: it meets a maximum there, and the two end together
# (a fold of G = 0). J is regular (sigma_min(J) 0.15 by Pinocchio), J_e is singular: an algorithmic
# singularity (Definition 3.1), reported at t = 0.923 s, and the plan stops there. Found by a search
# of 60 random lines and turns (3 met a fold; this one has the best-conditioned J), not designed.
name: iiwa_fold
mechanism:
  urdf: robots/iiwa14.urdf
  tip: iiwa_link_ee
path:
  frame: pose
  start: [-0.4037, 0.6363, 0.5157]
  orientation: {quaternion: [-0.27923014918348577, -0.2477407024992838, 0.610829029215631, 0.6982427695147437]}
  segments:
    - line: {to: [-0.2401, 0.2866, 0.477]}
      duration: 2.0
      orientation: {to: {quaternion: [-0.4240729323879245, -0.23005844826456462, 0.18291829071741175, 0.8566073530614992]}}
initial:
  auto: true
  guess: [1.514, 1.448, -1.6, 1.077, 1.306, -0.857, -1.002]
redundancy:
  constraints:
    centred:
      optimal:
        criterion: {joint_centering: {}}
        goal: minimize
settings:
  rate: 50
