"""Kinematics of both chain kinds, the planar chain (chain) and the URDF arm (spatial: position,
tool-axis and pose tasks): forward kinematics and derivatives, small-matrix linear
algebra (linalg), the per-configuration cache that criteria and constraints share (cache), and
the frame tree every frame writer reads (tree)."""
