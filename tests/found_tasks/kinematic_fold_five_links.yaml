# Found by a hunt (issue 35): five links, a line out to 0.9999 of the reach and back, joint centering.
# On the way back the branch runs into a kinematic fold at t = 2.811425 s; the corrector stalled at
# the round-off floor of G next to the singular J (1e-11) and the fold was reported as a `near` hit
# with a `lost` event at the same instant.
name: kinematic_fold_five_links
mechanism:
  links: [1.112, 0.455, 1.03, 0.472, 0.665]
path:
  start: [1.3169, 1.2303]
  segments:
  - {line: {to: [3.4969, -1.3093]}, duration: 2.0}
  - {line: {to: [1.3169, 1.2303]}, duration: 2.0}
initial:
  auto: true
redundancy:
  constraints:
    c:
      optimal:
        criterion: {joint_centering: {}}
        goal: minimize
settings:
  on_singularity: continue
  rate: 100
