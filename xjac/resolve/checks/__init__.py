"""What a trajectory must meet: `verdict` (the one verdict rule, for plan and analyze), `between` (the
requirements between samples), `requirements` (collisions and joint limits at samples), `sample_check`
(crossings missed between samples)."""
