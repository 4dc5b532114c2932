site_name: xjac
site_description: Redundancy resolution by the extended Jacobian (Baillieul), planar chains and URDF arms
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks/
hooks:
  - docs/hooks/site_files.py
theme:
  name: material
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Commands: commands.md
  - Task format: task-format.md
  - Spatial arms: spatial.md
  - Laps and compare: compare.md
  - The planner: planner.md
  - The log: log.md
  - The atlas: atlas.md
  - Sweeps: sweeps.md
  - Examples: examples.md
  - Speed: speed.md
  - Python API: api.md
  - Layout of the code: layout.md
