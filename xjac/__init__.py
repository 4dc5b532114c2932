"""xjac: redundancy resolution for planar redundant arms by the extended Jacobian (Baillieul).

Heavy modules are imported where they are used, so `import xjac` (and `xjac --help`) stays fast.
"""

__version__ = "0.1.0"
