# From issue 35: settings.kernel compiled and numpy disagreed on a hit time (0.005 s against 4.9e-6 s).
# The criterion (the last link's line distance) leaves the first three links' self-motion unresolved:
# J_e is singular to round-off from the start, and each kernel located round-off's det J_e sign
# changes elsewhere. The start is now the hit (algorithmic, t = 0), the same for both.
name: kernel_hit_singular_start
mechanism: {links: [0.955, 1.203, 1.116, 0.723]}
path:
  start: [1.712, -0.6888]
  segments:
    - {line: {to: [0.4545, -0.8724]}, duration: 1.9}
    - {hold: {}, duration: 0.3}
    - {line: {to: [-0.2, -1.2]}, duration: 1.5}
initial: {auto: true}
redundancy:
  constraints:
    far: {optimal: {criterion: {link_line_distance: {link: 4, point: [-1.9678, -1.8368]}}, goal: maximize}}
settings: {rate: 200, on_singularity: stop}
