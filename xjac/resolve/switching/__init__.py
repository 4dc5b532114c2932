"""Section 4's switching along the path: `switch` (the rules' policies), `transition` (a blend from one
constraint to another), `hold` (`on_joint_limit: hold`), `triggers` (when a rule fires)."""
