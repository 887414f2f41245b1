"""Monte-Carlo robustness studies of any diagram: N runs, varied parameters,
per-run summaries in a Parquet table, resumable.

A study is a diagram, parameter distributions (:mod:`.distributions`), a
number of samples, a study seed, metrics (:mod:`.metrics`) and failure
criteria. :func:`prepare` checks all of it and builds every case before any
run (one-line ``ValueError`` otherwise); :meth:`Study.run` runs the cases in
chunks on an executor (:mod:`diagrams.batch`: local processes or Dask) and
writes each finished chunk to ``OUT/parts/`` at once, so an interrupted study
resumes from what is written (``study.json`` holds what the study is; a
directory holding a different study is refused). Only the number of samples
may differ: the first n runs of a study do not depend on how many follow, so
a study grows (or is summarised at a smaller n) on the parts already written. The combined table
``OUT/runs.parquet`` has one row per run: ``index``, ``seed``, one column per
varied key, ``status`` (``ok`` / ``stopped``), ``error``, ``t_stop`` (s),
the metrics, ``failed``, ``run_s`` and ``cpu_s`` (wall and CPU time of the run, s).

Per-run noise seeds (default on): run i gets the diagram seed derived from
(study seed, i), so noise differs between runs and the same study gives the
same numbers wherever its chunks run.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from slipsim import jsonio
from slipsim.analysis.studies.distributions import Distribution
from slipsim.analysis.studies.metrics import Criterion, Metric, Summariser, check_metrics
from slipsim.diagrams.batch import Batch, Case, RunRecord, split
from slipsim.diagrams.model import Diagram

__all__ = ["Study", "prepare", "run_seed", "wilson"]

SCHEMA = 1


def run_seed(study_seed: int, index: int) -> int:
    """The diagram seed of run ``index`` (< 2**31, a pure function of both)."""
    return int(np.random.SeedSequence([int(study_seed), int(index), 0x5EED]).generate_state(1, np.uint32)[0] >> 1)


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval (95 % by default) of a probability from k of n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    den = 1 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, mid - half), min(1.0, mid + half))


def _check_range(batch: Batch, dist: Distribution, values: np.ndarray) -> np.ndarray:
    """The draws as the parameter takes them; ValueError if the distribution
    reaches outside the parameter's range (bounded: its support; unbounded:
    any draw)."""
    p, _ = batch.param_info(dist.key)
    if p.kind == "table":
        return values  # entries are checked by the block's factory per case
    lo, hi = dist.support()

    def outside(v):
        return (v < p.low) | (v > p.high) | ((v == p.low) & p.low_open) | ((v == p.high) & p.high_open)

    if dist.bounded() and (outside(np.array([lo]))[0] or outside(np.array([hi]))[0]):
        raise ValueError(f"--vary '{dist.text}': the distribution's support [{lo:g}, {hi:g}] is outside "
                         f"the parameter's range {p.range_text()} {p.unit}".rstrip())
    bad = outside(values)
    if bad.any():
        raise ValueError(f"--vary '{dist.text}': {int(bad.sum())} of {values.size} draws fall outside the parameter's "
                         f"range {p.range_text()} {p.unit} (e.g. {values[bad][0]:g}); use truncnormal or narrow it")
    if p.kind == "int":
        return np.round(values)
    return values


@dataclass
class Study:
    """A checked study, ready to run (see :func:`prepare`)."""

    diagram: Diagram
    batch: Batch
    vary: tuple[Distribution, ...]
    samples: int
    seed: int
    per_run_seeds: bool
    metrics: tuple[Metric, ...]
    criteria: tuple[Criterion, ...]
    chunk_size: int
    cases: list[Case]
    draws: dict[str, np.ndarray]

    # -- identity ---------------------------------------------------------------
    def description(self) -> dict:
        """What the study is (``study.json``): resuming requires the same."""
        return {
            "schema": SCHEMA,
            "diagram_source": self.diagram.source,
            "diagram_sha256": hashlib.sha256(self.diagram.to_yaml().encode()).hexdigest(),
            "vary": [d.text for d in self.vary],
            "samples": self.samples,
            "seed": self.seed,
            "per_run_seeds": self.per_run_seeds,
            "metrics": [m.text for m in self.metrics],
            "fail": [c.text for c in self.criteria],
            "chunk_size": self.chunk_size,
        }

    def chunks(self) -> list[list[Case]]:
        return split(self.cases, self.chunk_size)

    # -- running -----------------------------------------------------------------
    def run(self, out: str | os.PathLike, *, executor, progress: bool = True, overwrite: bool = False):
        """Run the chunks not yet written in ``out``; returns the runs table (pandas).

        A chunk's part file is written (atomically) as soon as it finishes;
        after an interruption the same call runs only the missing chunks.
        """
        out = Path(out)
        parts = out / "parts"
        self._claim(out, overwrite)
        parts.mkdir(parents=True, exist_ok=True)
        chunks = self.chunks()
        todo = [i for i, ch in enumerate(chunks) if not _part_ok(parts / _part_name(ch), [c.index for c in ch])]
        done_runs = sum(len(chunks[i]) for i in range(len(chunks)) if i not in set(todo))
        bar = _Bar(progress, self.samples, done_runs)
        t0, load0 = time.perf_counter(), _load()
        if done_runs:
            bar.note(f"resuming {out}: {done_runs} of {self.samples} runs already written")
        if todo:
            summariser = Summariser(self.metrics)
            sub = [chunks[i] for i in todo]
            for j, recs in executor.map_chunks(self.batch, sub, summariser):
                self._write_part(parts / _part_name(chunks[todo[j]]), recs)
                bar.update(recs)
        bar.close()
        wall = time.perf_counter() - t0
        #: what this call ran (a resumed study runs fewer than its samples)
        self.last_run = {"runs": self.samples - done_runs, "wall_s": wall, "load_average": [load0, _load()],
                         "runs_per_s": (self.samples - done_runs) / wall if wall > 0 else math.nan}
        return self.combine(out)

    def _claim(self, out: Path, overwrite: bool) -> None:
        desc = jsonio.plain(self.description())
        f = out / "study.json"
        if f.exists() and not overwrite:
            try:
                old = json.loads(f.read_text())  # as written: compared with the plain description
            except (OSError, ValueError):
                old = None
            # the number of samples may change: a study of n samples is the first
            # n runs of a larger one (draws and seeds are prefix-stable), so its
            # parts are shared; a part is reused only if it holds the same runs
            same = isinstance(old, dict) and {k: v for k, v in old.items() if k != "samples"} == {
                k: v for k, v in desc.items() if k != "samples"}
            if not same:
                diff = [k for k in desc if k != "samples" and (old or {}).get(k) != desc[k]] if isinstance(old, dict) else ["study.json"]
                raise ValueError(f"{out} holds a different study (differs in: {', '.join(diff)}); "
                                 "use another directory, or --overwrite to start afresh")
        if overwrite and (out / "parts").exists():
            for p in (out / "parts").glob("*.parquet"):
                p.unlink()
        out.mkdir(parents=True, exist_ok=True)
        jsonio.write(f, desc)

    def _frame(self, recs: Sequence[RunRecord]):
        import pandas as pd

        rows = []
        by_index = {c.index: c for c in self.cases}
        for r in recs:
            case = by_index[r.index]
            row = {"index": r.index, "seed": -1 if case.seed is None else case.seed}
            for d in self.vary:
                row[d.key] = float(case.params[d.key])
            row["status"] = "ok" if r.ok else "stopped"
            row["error"] = r.error
            row["t_stop"] = r.t_stop
            for m in self.metrics:
                row[m.name] = r.value[m.name] if r.ok else math.nan
            row["run_s"] = r.run_s
            row["cpu_s"] = r.cpu_s
            rows.append(row)
        df = pd.DataFrame(rows)
        df["failed"] = self.failed(df)
        return df

    def failed(self, df) -> np.ndarray:
        """A run fails when any criterion holds (stopped runs: False; see ``status``)."""
        f = np.zeros(len(df), dtype=bool)
        for c in self.criteria:
            f |= c.holds(df[c.metric].to_numpy()) & (df["status"].to_numpy() == "ok")
        return f

    def _write_part(self, path: Path, recs: Sequence[RunRecord]) -> None:
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        self._frame(recs).to_parquet(tmp, engine="pyarrow", index=False)
        os.replace(tmp, path)  # atomic: a part is whole or absent

    def combine(self, out: Path):
        """``runs.parquet`` from the part files (sorted by run index)."""
        import pandas as pd

        files = [out / "parts" / _part_name(ch) for ch in self.chunks()]
        files = [f for f in files if f.exists()]
        df = pd.concat([pd.read_parquet(f) for f in files], ignore_index=True) if files else self._frame([])
        df = df[df["index"] < self.samples]
        df = df.sort_values("index", ignore_index=True)
        if len(df) == self.samples:
            df.to_parquet(out / "runs.parquet", engine="pyarrow", index=False)
        return df

    def diagram_for(self, index: int) -> Diagram:
        """The diagram of run ``index`` with its parameters and seed, for :func:`diagrams.simulate`."""
        return self.batch.diagram_for(self.cases[index])


def _load() -> float:
    """1-minute load average (NaN where the platform has none)."""
    try:
        return float(os.getloadavg()[0])
    except (AttributeError, OSError):
        return math.nan


def _part_name(chunk: Sequence[Case]) -> str:
    """Named by the runs it holds (first index, count): studies of different
    sizes in one directory share the chunks they have in common."""
    return f"part_{chunk[0].index:07d}_{len(chunk)}.parquet"


def _part_ok(path: Path, indices: list[int]) -> bool:
    """The part exists, reads, and holds exactly these runs (else it is run again)."""
    if not path.exists():
        return False
    try:
        import pyarrow.parquet as pq

        got = pq.read_table(path, columns=["index"]).column("index").to_pylist()
    except Exception:  # a damaged part is run again
        return False
    return got == indices


def prepare(
    diagram: Diagram,
    vary: Sequence[Distribution],
    *,
    samples: int,
    seed: int = 0,
    metrics: Sequence[Metric],
    criteria: Sequence[Criterion] = (),
    per_run_seeds: bool = True,
    chunk_size: int = 25,
) -> Study:
    """Check a study and build every case, before any run.

    ValueError (one line) for: fewer than 1 sample, a key naming no block or
    parameter (or a non-numeric one), a key varied twice, a distribution
    outside the parameter's range, a case a block's factory rejects, a metric
    on a signal the diagram does not output, a criterion on no metric.
    """
    if int(samples) < 1:
        raise ValueError(f"--samples must be at least 1, got {samples}")
    if int(chunk_size) < 1:
        raise ValueError(f"chunk size must be at least 1, got {chunk_size}")
    keys = [d.key for d in vary]
    for k in keys:
        if keys.count(k) > 1:
            raise ValueError(f"--vary: '{k}' is varied twice")
    outputs = [f"{n}.{s}" for n, b in diagram.blocks.items() for s in b.output_labels]
    check_metrics(metrics, criteria, outputs)
    log = sorted({m.signal for m in metrics})
    batch = Batch(diagram, log=log)
    draws = {}
    for d in vary:
        batch.param_info(d.key)  # unknown block/parameter: one line
        draws[d.key] = _check_range(batch, d, d.draw(int(samples), seed))
    cases = [Case(i, {k: float(draws[k][i]) for k in keys}, run_seed(seed, i) if per_run_seeds else None)
             for i in range(int(samples))]
    for c in cases:
        try:
            batch.vectors(c.params, c.seed)
        except ValueError as exc:
            raise ValueError(f"sample {c.index} ({', '.join(f'{k}={v:g}' for k, v in c.params.items())}): {exc}") from None
    return Study(diagram, batch, tuple(vary), int(samples), int(seed), per_run_seeds, tuple(metrics), tuple(criteria),
                 int(chunk_size), cases, draws)


class _Bar:
    """Progress on stderr: runs done, stopped, failing, rate and time left."""

    def __init__(self, enabled: bool, total: int, done: int) -> None:
        self.enabled, self.total, self.done, self.start_done = enabled, total, done, done
        self.stopped = 0
        self.t0 = time.perf_counter()
        self.last = 0.0

    def note(self, text: str) -> None:
        if self.enabled:
            print(text, file=sys.stderr)

    def update(self, recs: Sequence[RunRecord]) -> None:
        self.done += len(recs)
        self.stopped += sum(not r.ok for r in recs)
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self.last < 0.5 and self.done < self.total:
            return
        self.last = now
        el = now - self.t0
        rate = (self.done - self.start_done) / el if el > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else math.inf
        sys.stderr.write(f"\r  montecarlo {self.done:>7d}/{self.total} runs  {self.stopped} stopped  "
                         f"{rate:7.1f} runs/s  ~{left / 60:5.1f} min left ")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled and self.done > self.start_done:
            sys.stderr.write("\n")
            sys.stderr.flush()
