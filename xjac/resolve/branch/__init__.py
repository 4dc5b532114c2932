"""Following the tip path on one constraint's branch: pseudo-arclength `continuation` of the segment's
solution branch and its singular points, `sampling` (samples from its nodes), `passage` (passing a fold
with `on_singularity: continue`), `follow` (segment by segment), the `start` solve, the plan's
`backends` and `assemble` (a Run from the samples)."""
