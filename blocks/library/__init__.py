"""Generic blocks that know nothing of the paper: sources, sums, integrators, lags,
linear systems, counter-based noise."""
