# tasks/pick_and_place_limits.yaml's path with sin2 (the paper's manipulability stand-in) alone and
# the elbow joint 3 limited to [-60, 100] deg. Left to itself (on_joint_limit: continue) the
# optimum takes joint 3 past 100 deg at t = 0.535 s and then meets an algorithmic singularity
# (exit 3). With `hold` the plan holds joint 3 at 100 deg less settings.hold_margin from where the
# branch reaches it, the three-bar then moving as a square system (J with the row of theta_3),
# and switches back where the held arm meets sin2's optimum again; the same on the way back: four
# switches, every joint inside its limits, exit 0 (sample_runs/pick_and_place_hold.*).
name: pick_and_place_hold
mechanism:
  links: [1.0, 1.0, 1.0]
  joint_limits: [["-180 deg", "180 deg"], ["-180 deg", "180 deg"], ["-60 deg", "100 deg"]]
path:
  start: [2.2, 0.6]
  segments:
    - {line: {to: [0.9, -1.4]}, duration: 2.0}
    - {hold: {}, duration: 0.5}
    - {line: {to: [2.2, 0.6]}, duration: 2.0}
initial:
  auto: true
redundancy:
  constraints:
    manip: {optimal: {criterion: {sin2: {}}, goal: maximize}}
settings:
  rate: 200
  on_joint_limit: hold
