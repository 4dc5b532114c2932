"""Task files: the YAML format (spec), loading with line:column marks (load), Task -> Problem (build)."""
