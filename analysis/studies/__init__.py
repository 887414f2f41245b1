"""Studies of any diagram over many runs (generic: no paper model here).

``montecarlo``: parameter distributions, per-run metrics, failure criteria,
Parquet output, resume, local processes or Dask (:mod:`diagrams.batch`);
``distributions`` and ``metrics`` are its specification languages;
``fig_montecarlo`` draws its figures.
"""
