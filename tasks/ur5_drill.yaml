# A UR5 drills along a line: its tool0 z axis points straight down while the tool point moves
# across the table, the spin about the drill free (a tool-axis task: 3 position rows and 2
# direction rows, m = 5, on 6 joints: one spare freedom), resolved by keeping the joints centred.
# The UR5 is example-robot-data's (tasks/robots/ur5.urdf, copied unchanged).
name: ur5_drill
mechanism:
  urdf: robots/ur5.urdf
  tip: tool0
path:
  frame: axis
  axis: [0, 0, 1]                 # the drill, in tool0's frame
  direction: [0, 0, -1]           # pointing down
  start: [0.45, 0.10, 0.30]
  segments:
    - line: {to: [0.45, -0.25, 0.30]}
      duration: 2.0
    - line: {to: [0.55, -0.25, 0.20]}
      duration: 1.0
      direction: {to: [0.3, 0, -1]}   # tilt the drill 17 degrees while plunging
initial:
  auto: true
  guess: [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]
redundancy:
  constraints:
    centred:
      optimal:
        criterion: {joint_centering: {}}
        goal: minimize
settings:
  rate: 100
