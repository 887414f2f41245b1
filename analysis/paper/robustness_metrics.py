"""Default Monte-Carlo metrics and slip criteria for diagrams of the paper's loop.

Found by the roles the blocks declare (:mod:`slipsim.blocks.roles`), never by
block type, so the reduced ``slider``, the ``distributed_slider`` or a user's
plant that declares the roles all get them:

* ``slip_rotation`` (rad), ``slip_translation`` (m): excursions of the outputs
  of a block with the ``SLIP`` role (the slider's θ, the integral of ω about
  the CoR, and its translational slip, the integral of ω c); excursion =
  max |x − x(0)|;
* ``f_n_peak``, ``f_n_final`` (N), ``settle_f_n`` (s, the last time f_n is
  outside ±5 % of its final value): the ``GRASP_FORCE`` output (the finger's f_n);
* ``S_peak``, ``S_mean`` (-): the ``SLIP_INDICATOR`` output (S of (19));
  ``S_at_limit``: the fraction of the run with S > 0.99, i.e. at the friction
  limit (pivoting relies on it, slipping avoidance should not).

With one block of a role the metric names are as above; with several (two
plants, say) each block's metrics are prefixed by its name
(``left_slip_rotation``) and the slip criteria hold for each.

Default slip criteria (a run *slips*): more than 1 mm of translation or 1° of
rotation in the hand, an engineer's tolerance for a held object, not the
paper's (it reports slip velocities, not a tolerance); override with --fail.
"""

from __future__ import annotations

import math

from slipsim.analysis.studies.metrics import Criterion, Metric
from slipsim.blocks import roles
from slipsim.diagrams.model import Diagram

__all__ = ["default_metrics", "default_criteria", "SLIP_TRANSLATION_M", "SLIP_ROTATION_RAD"]

SLIP_TRANSLATION_M = 1e-3
SLIP_ROTATION_RAD = math.radians(1.0)


def _named(diagram: Diagram, role: str) -> list[tuple[str, str, object]]:
    """(metric name prefix, block, role value) of every block with ``role``."""
    names = roles.with_role(diagram.block_types, role)
    return [("" if len(names) == 1 else f"{n}_", n, roles.role_of(diagram.block_types[n], role)) for n in names]


def default_metrics(diagram: Diagram) -> list[Metric]:
    """The metrics above for the roles the diagram's blocks declare (empty if none)."""
    out: list[Metric] = []
    for pre, n, slip in _named(diagram, roles.SLIP):
        out += [Metric(f"{pre}slip_rotation", "excursion", f"{n}.{slip['rotation']}"),
                Metric(f"{pre}slip_translation", "excursion", f"{n}.{slip['translation']}")]
    for pre, n, y in _named(diagram, roles.GRASP_FORCE):
        out += [Metric(f"{pre}f_n_peak", "peak", f"{n}.{y}"), Metric(f"{pre}f_n_final", "final", f"{n}.{y}"),
                Metric(f"{pre}settle_f_n", "settle", f"{n}.{y}", 0.05)]
    for pre, n, y in _named(diagram, roles.SLIP_INDICATOR):
        out += [Metric(f"{pre}S_peak", "peak", f"{n}.{y}"), Metric(f"{pre}S_mean", "mean", f"{n}.{y}"),
                Metric(f"{pre}S_at_limit", "frac_above", f"{n}.{y}", 0.99)]
    return out


def default_criteria(metrics: list[Metric]) -> list[Criterion]:
    """Slip: translation > 1 mm or rotation > 1° (for every slip metric present)."""
    out = []
    for m in metrics:
        if m.name.endswith("slip_translation"):
            out.append(Criterion(m.name, ">", SLIP_TRANSLATION_M))
        elif m.name.endswith("slip_rotation"):
            out.append(Criterion(m.name, ">", SLIP_ROTATION_RAD))
    return out
