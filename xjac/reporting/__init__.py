"""Reports for people and programs: the plan report, log analysis, and plots."""
