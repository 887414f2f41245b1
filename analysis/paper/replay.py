"""Replay a recorded tactile log through the paper's estimator and controller.

What would the CoR estimator (13)-(16), the velocity observer (21)-(22), the
slippage indicator (37) and the controller's force reference (34)-(36) have said
on a log from a real gripper? :func:`replay_diagram` cuts that part out of a
closed-loop diagram (by default the shipped ``slip_avoidance``; any diagram of the
user's with the same blocks and their parameters): every block upstream of the
force reference ``f_ref`` down to the tactile sensor, with the sensor's measured
outputs (``f_t_m``, ``tau_m``, ``f_n_m``) replaced by the recorded ``f_t``,
``tau``, ``f_n``. The plant, the sensor and the gripper are left out: the
recording is the truth, and nothing feeds back.

The cut diagram runs at the sensor's rate, so a log written by a simulated run at
that rate replays to the same numbers the closed loop computed (tested to
numerical precision).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
import yaml

from slipsim import diagrams
from slipsim.blocks.library.recorded import recorded
from slipsim.blocks.library.recordings import Recording, RecordingError

__all__ = ["SENSOR_SIGNALS", "replay_diagram", "observe", "Replay", "OUTPUTS"]

#: measured sensor output -> recorded signal name
SENSOR_SIGNALS = {"f_t_m": "f_t", "tau_m": "tau", "f_n_m": "f_n"}

#: (block type, output) -> column name in what ``observe`` writes
OUTPUTS = {
    ("cor_estimator", "c_tilde"): "c_tilde",
    ("observer", "omega_hat"): "omega_hat",
    ("observer", "z_hat"): "z_hat",
    ("slip_indicator", "S"): "S",
    ("grasp_sum", "f_ref"): "f_ref",
    ("pi_s", "f_pi"): "f_pi",
    ("cd_filter", "f_cd"): "f_cd",
}


def _one(diagram: diagrams.Diagram, btype: str) -> str:
    names = [n for n, s in diagram.specs.items() if s.type == btype]
    if len(names) != 1:
        raise ValueError(f"{diagram.source}: replay needs exactly one '{btype}' block, found {len(names) or 'none'}"
                         f"{' (' + ', '.join(names) + ')' if names else ''}")
    return names[0]


def _upstream(diagram: diagrams.Diagram, start: str, stop: str) -> list[str]:
    """Blocks whose outputs reach ``start`` (itself included) without passing ``stop``."""
    drivers: dict[str, set[str]] = {}
    for c in diagram.connections:
        drivers.setdefault(c.dst, set()).add(c.src)
    seen, todo = {start}, [start]
    while todo:
        for src in drivers.get(todo.pop(), ()):
            if src != stop and src not in seen:
                seen.add(src)
                todo.append(src)
    return [n for n in diagram.specs if n in seen]  # file order


def replay_diagram(diagram: diagrams.Diagram | str, recording: Recording, *, rate: float | None = None,
                   params: Mapping[str, Any] | None = None) -> diagrams.Diagram:
    """The estimator and controller of ``diagram`` driven by ``recording``.

    Parameters
    ----------
    diagram : Diagram or str
        A closed loop with one ``sensor`` and one ``grasp_sum`` block (a shipped
        name, a path or a Diagram).
    recording : Recording
        With signals ``f_t`` (N), ``tau`` (N·m), ``f_n`` (N); other signals (e.g.
        a ground-truth ``omega``) are played and logged alongside.
    rate : float, optional
        Run the estimator blocks at this rate (Hz) instead of the diagram's own
        (e.g. the log's rate); the observer's RK4 step follows.
    params : mapping, optional
        ``{"block.param": value}`` overrides (``with_params``), e.g. the object.

    Returns
    -------
    Diagram
        Duration = the recording's span; the recorded block is named ``log``.
    """
    d = diagrams.load(diagram) if not isinstance(diagram, diagrams.Diagram) else diagram
    if params:
        d = d.with_params(dict(params))
    sensor, keep = _estimator_side(d)
    missing = [s for s in ("f_t", "tau", "f_n") if s not in recording]
    if missing:
        raise RecordingError(f"missing signal(s) {', '.join(missing)} (has {', '.join(recording.names)})",
                             where=recording.source)
    raw = d.to_dict()
    dt = float(d.blocks[sensor].kernel.dt)
    blocks = {n: raw["blocks"][n] for n in keep}
    if rate is not None:
        if not rate > 0:
            raise ValueError(f"rate must be > 0 Hz, got {rate!r}")
        dt = 1.0 / float(rate)
        for b in blocks.values():
            if b.get("dt"):
                b["dt"] = dt
    conns, fed = _cut_connections(d, blocks, sensor)
    # placeholders make the cut a valid diagram; add_block then drives the same
    # inputs from the recording (the placeholders end up driving nothing)
    for k, (sig, dst) in enumerate(fed):
        blocks[f"hold{k}"] = {"type": "constant", "params": {"value": 0.0}}
        conns.append(f"hold{k}.y -> {dst}")
    span = float(recording.t[-1] - recording.t[0])
    cut = {
        "description": f"replay of a recording through the estimator of {d.source}",
        "duration": span,
        "base_step": dt,
        "seed": raw.get("seed", 0),
        "solver": raw["solver"],
        "blocks": blocks,
        "connections": conns,
        "log": keep,
    }
    base = diagrams.load(yaml.safe_dump(cut, sort_keys=False), name=d.source)
    log = recorded(name="log", dt=dt, data=recording)
    drop = [f"hold{k}.y -> {dst}" for k, (_, dst) in enumerate(fed)]
    out = base.add_block("log", log, [f"log.{sig} -> {dst}" for sig, dst in fed], remove=drop)
    return out.replace(log=["log", *keep])


def _estimator_side(d: diagrams.Diagram) -> tuple[str, list[str]]:
    """The sensor block and the blocks between it and the grasp-force sum (estimator and
    controller); ValueError when the force reference also depends on the plant."""
    sensor, fsum = _one(d, "sensor"), _one(d, "grasp_sum")
    keep = _upstream(d, fsum, stop=sensor)
    plant_side = [n for n in keep if d.blocks[n].kernel.dt == 0 and d.blocks[n].nstates > 0]
    if plant_side:
        raise ValueError(
            f"{d.source}: the force reference depends on {', '.join(plant_side)} other than through the "
            f"sensor '{sensor}': it cannot be replayed from a log"
        )
    return sensor, keep


def _cut_connections(d: diagrams.Diagram, blocks: Mapping[str, Any], sensor: str) -> tuple[list[str], list[tuple[str, str]]]:
    """The connections among ``blocks``, and (log signal, ``"block.input"``) for each
    input the sensor fed (a wrench log feeds them instead)."""
    conns, fed = [], []
    for c in d.connections:
        if c.dst in blocks and c.src in blocks:
            conns.append(str(c))
        elif c.dst in blocks and c.src == sensor:
            if c.src_signal not in SENSOR_SIGNALS:
                raise ValueError(f"{d.source}: '{c}' reads sensor output '{c.src_signal}', which a wrench log does not hold")
            fed.append((SENSOR_SIGNALS[c.src_signal], f"{c.dst}.{c.dst_signal}"))
        elif c.dst in blocks:
            raise ValueError(f"{d.source}: '{c}' feeds the estimator from '{c.src}', which replay leaves out")
    return conns, fed


@dataclass
class Replay:
    """What :func:`observe` returns: the run and the named columns."""

    result: Any  # diagrams.Result
    columns: dict[str, np.ndarray]
    units: dict[str, str]
    diagram: diagrams.Diagram

    def summary(self) -> dict[str, Any]:
        c = self.columns
        out: dict[str, Any] = {
            "samples": int(c["t"].size),
            "duration_s": float(c["t"][-1] - c["t"][0]),
            "S_max": float(np.max(c["S"])),
            "fraction_S_above_1": float(np.mean(c["S"] > 1.0)),
            "omega_hat_abs_max_rad_s": float(np.max(np.abs(c["omega_hat"]))),
            "f_ref_final_N": float(c["f_ref"][-1]),
            "f_ref_max_N": float(np.max(c["f_ref"])),
        }
        if "omega" in c:
            err = c["omega_hat"] - c["omega"]
            out["omega_rmse_rad_s"] = float(np.sqrt(np.mean(err ** 2)))
        return out


def observe(recording: Recording, diagram: diagrams.Diagram | str = "slip_avoidance", *, rate: float | None = None,
            params: Mapping[str, Any] | None = None, progress: bool = False) -> Replay:
    """Run :func:`replay_diagram` and collect ω̂, c̃, S, f_ref (and the inputs).

    Returns
    -------
    Replay
        ``columns``: ``t`` (s, run time from the first sample), the recorded
        signals, and ``c_tilde``, ``omega_hat`` (rad/s), ``z_hat`` (rad), ``S``,
        ``f_ref``, ``f_pi``, ``f_cd`` (N) where the diagram has those blocks.
    """
    d = replay_diagram(diagram, recording, rate=rate, params=params)
    r = diagrams.simulate(d, progress=progress)
    cols: dict[str, np.ndarray] = {"t": r.t}
    units: dict[str, str] = {"t": "s"}
    for n, u in zip(recording.names, recording.units):
        cols[n] = r[f"log.{n}"]
        units[n] = u
    for name, spec in d.specs.items():
        for (btype, sig), col in OUTPUTS.items():
            if spec.type == btype and f"{name}.{sig}" in r and col not in cols:
                cols[col] = r[f"{name}.{sig}"]
                units[col] = r.units.get(f"{name}.{sig}", "")
    return Replay(r, cols, units, d)
