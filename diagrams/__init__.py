"""YAML closed-loop diagrams of slipsim blocks, their validation and the
multi-rate simulator. ``diagrams`` uses ``blocks`` and never ``analysis``."""
