"""Swap the plant of a diagram: the reduced ``slider`` or the ``distributed_slider``.

The distributed plant (:mod:`blocks.paper.distributed_slider`) is a drop-in for
the reduced slider: same inputs, same output names (plus extras), the same
contact parameters. In a YAML file the swap is one line (``type: slider`` ->
``type: distributed_slider``); :func:`swap_plant` does it on a loaded diagram,
for every block of type ``slider``, keeping its parameters.

:func:`comparison_rows` and :func:`comparison_table` put the experiment summaries
of both plants side by side with the paper's values (``slipsim reproduce --plant
both``).
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["PLANTS", "swap_plant", "comparison_rows", "comparison_table"]

#: Plant choices: block type of each.
PLANTS = {"reduced": "slider", "distributed": "distributed_slider"}


def swap_plant(diagram, plant: str, **params: Any):
    """A new validated diagram whose slider blocks are the chosen plant.

    Parameters
    ----------
    diagram : diagrams.Diagram
    plant : {"reduced", "distributed"}
    **params
        Extra parameters of the new plant blocks (e.g. ``cells=31``, ``substeps=8``).

    Raises
    ------
    ValueError
        Unknown plant, or a diagram without a slider block.
    """
    from slipsim import diagrams

    if plant not in PLANTS:
        raise ValueError(f"unknown plant {plant!r} (valid: {', '.join(PLANTS)})")
    new_type = PLANTS[plant]
    d = diagram.to_dict()
    plants = [n for n, b in d["blocks"].items() if b["type"] in PLANTS.values()]
    if not plants:
        raise ValueError(f"{diagram.source}: no slider block to swap (types {', '.join(PLANTS.values())})")
    if all(d["blocks"][n]["type"] == new_type for n in plants) and not params:
        return diagram
    for n in plants:
        b = d["blocks"][n]
        b["type"] = new_type
        b.pop("dt", None)  # both plants' default rate (continuous / 1 ms)
        b["params"] = {**b.get("params", {}), **params}
    import yaml

    text = yaml.safe_dump(d, sort_keys=False, allow_unicode=True)
    return diagrams.load(text, name=f"{diagram.source} [{plant} plant]")


def comparison_rows(reduced: list[dict], distributed: list[dict]) -> list[dict]:
    """Merge two :func:`analysis.paper.experiments.summary_rows` lists by (experiment, quantity).

    Each row: ``experiment, quantity, unit, paper, reduced, distributed, diff``
    (distributed / reduced − 1, or ``None``), ``note`` (the reduced run's note).
    """
    by_key = {(r["experiment"], r["quantity"]): r for r in distributed}
    out = []
    seen = set()
    for r in reduced:
        k = (r["experiment"], r["quantity"])
        seen.add(k)
        d = by_key.get(k, {})
        red, dis = r.get("sim"), d.get("sim")
        diff = None
        if red is not None and dis is not None and red != 0.0 and math.isfinite(red) and math.isfinite(dis):
            diff = dis / red - 1.0
        out.append({"experiment": k[0], "quantity": k[1], "unit": r["unit"], "paper": r["paper"],
                    "reduced": red, "distributed": dis, "diff": diff, "note": r.get("note", "")})
    for k, d in by_key.items():
        if k not in seen:
            out.append({"experiment": k[0], "quantity": k[1], "unit": d["unit"], "paper": d["paper"],
                        "reduced": None, "distributed": d.get("sim"), "diff": None, "note": d.get("note", "")})
    return out


def comparison_table(rows: list[dict]) -> str:
    """Markdown table of :func:`comparison_rows` (torques in N·mm, lengths in mm)."""
    from slipsim.analysis.paper.experiments import _fmt

    lines = ["| experiment | quantity | paper | reduced | distributed | distr./red. − 1 |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        dd = "–" if r["diff"] is None else f"{100 * r['diff']:+.1f} %"
        lines.append(f"| {r['experiment']} | {r['quantity']} | {_fmt(r['paper'], r['unit'])} | "
                     f"{_fmt(r['reduced'], r['unit'])} | {_fmt(r['distributed'], r['unit'])} | {dd} |")
    return "\n".join(lines)
