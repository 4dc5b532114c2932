"""Kinematic and algorithmic singularities (Definition 3.1, Theorem 3.2): measures and kinds."""
