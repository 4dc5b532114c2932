"""The redundancy model: criteria g, constraints G (Theorem 3.1), their row scales, the transition
blend, and the one minimum-norm Newton projection onto f = x, G = 0."""
