"""Default Monte-Carlo metrics and slip criteria for diagrams of the paper's loop.

For a diagram with the paper's plant (a ``slider``), finger (``finger``) and
slip indicator (``slip_indicator``), whatever the blocks are named:

* ``slip_rotation`` (rad): excursion of the slider's rotation θ (the integral
  of ω about the CoR), ``slip_translation`` (m): excursion of its
  translational slip (the integral of ω c); excursion = max |x − x(0)|;
* ``f_n_peak``, ``f_n_final`` (N): grasp force;
* ``S_peak``, ``S_mean`` (-): the slip indicator (19); ``S_at_limit``: the
  fraction of the run with S > 0.99, i.e. at the friction limit (pivoting
  relies on it, slipping avoidance should not);
* ``settle_f_n`` (s): the last time f_n is outside ±5 % of its final value.

Default slip criteria (a run *slips*): more than 1 mm of translation or 1° of
rotation in the hand, an engineer's tolerance for a held object, not the
paper's (it reports slip velocities, not a tolerance); override with --fail.
"""

from __future__ import annotations

import math

from slipsim.analysis.studies.metrics import Criterion, Metric
from slipsim.diagrams.model import Diagram

__all__ = ["default_metrics", "default_criteria", "SLIP_TRANSLATION_M", "SLIP_ROTATION_RAD"]

SLIP_TRANSLATION_M = 1e-3
SLIP_ROTATION_RAD = math.radians(1.0)


def _one(diagram: Diagram, block_type: str) -> str | None:
    names = [n for n, b in diagram.blocks.items() if b.block_type == block_type]
    return names[0] if len(names) == 1 else None


def default_metrics(diagram: Diagram) -> list[Metric]:
    """The metrics above for the blocks the diagram has (empty if none)."""
    out: list[Metric] = []
    slider, finger, ind = (_one(diagram, t) for t in ("slider", "finger", "slip_indicator"))
    if slider:
        out += [Metric("slip_rotation", "excursion", f"{slider}.theta"),
                Metric("slip_translation", "excursion", f"{slider}.slip")]
    if finger:
        out += [Metric("f_n_peak", "peak", f"{finger}.f_n"), Metric("f_n_final", "final", f"{finger}.f_n"),
                Metric("settle_f_n", "settle", f"{finger}.f_n", 0.05)]
    if ind:
        out += [Metric("S_peak", "peak", f"{ind}.S"), Metric("S_mean", "mean", f"{ind}.S"),
                Metric("S_at_limit", "frac_above", f"{ind}.S", 0.99)]
    return out


def default_criteria(metrics: list[Metric]) -> list[Criterion]:
    """Slip: translation > 1 mm or rotation > 1° (for the metrics present)."""
    names = {m.name for m in metrics}
    out = []
    if "slip_translation" in names:
        out.append(Criterion("slip_translation", ">", SLIP_TRANSLATION_M))
    if "slip_rotation" in names:
        out.append(Criterion("slip_rotation", ">", SLIP_ROTATION_RAD))
    return out
