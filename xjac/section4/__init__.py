"""Section 4 geometry: the sheets of a constraint over a tip point, and the curves where two constraints meet."""
