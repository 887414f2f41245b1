"""Linear analysis of diagrams: operating points, linearisation (continuous and
sampled-data), loop openings, margins and robustness maps."""
