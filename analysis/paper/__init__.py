"""The paper's studies: its four experiments, the design loads, the synthetic
sliding campaign and the identification of the contact parameters (32)-(33)."""
