"""Analysis of slipsim diagrams: operating points, linearisation, margins,
robustness sweeps, identification, the paper's experiments and the command line.

Imports flow one way: ``analysis`` uses ``diagrams`` and ``blocks``; neither of those
imports ``analysis``.
"""
