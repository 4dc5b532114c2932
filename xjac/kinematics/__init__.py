"""Kinematics of a planar chain: forward kinematics and derivatives (chain), small-matrix linear
algebra (linalg), and the per-configuration cache that criteria and constraints share (cache)."""
