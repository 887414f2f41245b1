"""Mutation fuzz of the shipped diagrams (issue #14): nothing but one-line DiagramErrors.

The generator (``tests/fuzz_mutants.py``) makes broken or extreme-but-valid variants
of the shipped diagrams in 28 classes. The default suite classifies a fast, seeded
subset in-process; ``-m slow`` runs 10,000 mutants in worker processes with a time
and memory limit per mutant, accepted ones simulated over a short horizon.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import fuzz_mutants as F  # noqa: E402

from slipsim import diagrams  # noqa: E402
from slipsim.diagrams import DiagramError  # noqa: E402
from slipsim.diagrams._yaml import MAX_CHARS, MAX_DEPTH  # noqa: E402

BASE = diagrams.shipped("slip_avoidance").read_text()

def _check_one(tmp_path: Path, index: int, simulate: bool) -> tuple[str, str]:
    cls, _, data = F.mutant(1234, index)
    p = tmp_path / f"m{index}.yaml"
    p.write_bytes(data)
    t0 = time.perf_counter()
    outcome, detail = F.classify(str(p), simulate=simulate, horizon=0.01)
    assert time.perf_counter() - t0 < 30, f"mutant {index} ({cls}) took too long"
    assert outcome in ("rejected", "accepted_ran", "accepted_stopped"), f"mutant {index} ({cls}): {outcome}: {detail}"
    return cls, outcome


def test_fuzz_fast_subset(tmp_path):
    """One seeded mutant of every class (a few of them simulated)."""
    seen = {}
    for k in range(len(F.CLASSES)):
        cls, outcome = _check_one(tmp_path, k, simulate=(k % 9 == 0))
        seen.setdefault(cls, set()).add(outcome)
    assert set(seen) == set(F.CLASSES)


@pytest.mark.parametrize("tag", F.TAGS)
def test_every_explicit_tag_is_a_line(tag):
    text = BASE.replace("seed: 1 ", f"seed: {tag} ", 1)
    try:
        diagrams.load(text, name="t.yaml")
    except DiagramError as exc:
        assert F.message_ok(str(exc), "t.yaml") == "", str(exc)
        assert exc.line == 21  # the seed's line
    # accepted (e.g. !!int 0xff as a seed) is fine too: it went through validation


@pytest.mark.parametrize("where", range(6))
def test_alias_bombs_refused_fast(where):
    import random

    rng = random.Random(where)
    for _ in range(8):  # the generator places the bomb in one of six places
        text = F.m_alias_bombs(rng, BASE)
        t0 = time.perf_counter()
        with pytest.raises(DiagramError) as info:
            diagrams.load(text, name="bomb.yaml")
        assert time.perf_counter() - t0 < 2.0
        assert F.message_ok(str(info.value), "bomb.yaml") == "", str(info.value)


def test_alias_bomb_names_the_anchor_line():
    bomb, ref = F._alias_bomb(9, 9)
    text = BASE.replace("\nblocks:\n", "\n" + bomb + "\nblocks:\n  x: " + ref + "\n", 1)
    anchor_line = text.split("\n").index("  - &a8 [" + ", ".join(["*a7"] * 9) + "]") + 1
    with pytest.raises(DiagramError, match="alias bomb") as info:
        diagrams.load(text, name="b.yaml")
    assert info.value.line <= anchor_line


def test_recursive_alias_and_depth():
    with pytest.raises(DiagramError, match="contains it"):
        diagrams.load(BASE.replace("\nblocks:\n", "\nrec: &r [*r]\nblocks:\n", 1), name="r.yaml")
    for depth in (MAX_DEPTH + 1, 100000):
        t0 = time.perf_counter()
        with pytest.raises(DiagramError, match="deeper than"):
            diagrams.load(BASE + "\ndeep: " + "[" * depth + "]" * depth + "\n", name="d.yaml")
        assert time.perf_counter() - t0 < 2.0
    ok = BASE + "\nshared2: " + "[" * 10 + "]" * 10 + "\n"
    with pytest.raises(DiagramError, match="unknown top-level key"):  # parsed, then the key is unknown
        diagrams.load(ok, name="ok.yaml")


@pytest.mark.parametrize("text,field,match", [
    ("seed: 1e300", "seed", r"\[0, 2\^52\)"),
    ("seed: 0x" + "f" * 300, "", "too large"),
    ("duration: 1" + "0" * 400, "", "too large"),
    ("duration: 1e308", "duration", "above the 1e\\+09 s"),
    ("base_step: 1e20", "base_step", "above the 1e\\+09 s"),
])
def test_huge_numbers(text, field, match):
    key = text.split(":")[0]
    lines = [ln if not ln.startswith(key + ":") else text for ln in BASE.split("\n")]
    with pytest.raises(DiagramError, match=match) as info:
        diagrams.load("\n".join(lines), name="h.yaml")
    assert info.value.field == field and info.value.line


def test_huge_int_parameters_and_table_rows():
    d = diagrams.load("slip_avoidance")
    for value in (10**400, -(10**400)):
        with pytest.raises(DiagramError, match="finite"):
            d.with_params({"pi.k_p": value})
    with pytest.raises(DiagramError, match="finite"):
        d.with_params({"load.pulses": [[10**400, 0.1, 1.0, 0.0]]})
    with pytest.raises(DiagramError, match="above the"):
        d.with_params({"sensor.dt": 1e308})


def test_solver_integer_options_capped():
    for k, v in (("max_substeps", 10**30), ("stiff_substeps", 2**64), ("jacobian_age", 10**30)):
        text = BASE.replace("solver: {method: auto,", f"solver: {{{k}: {v}, method: auto,", 1)
        with pytest.raises(DiagramError, match="at most") as info:
            diagrams.load(text, name="s.yaml")
        assert info.value.field == f"solver.{k}"


def test_messages_are_clipped():
    long_name = "b" * 5000
    text = BASE.replace("lift.a -> load.a_lift", f"lift.a -> load.{long_name}", 1)
    with pytest.raises(DiagramError) as info:
        diagrams.load(text, name="c.yaml")
    assert len(str(info.value)) <= F.MAX_MESSAGE and "\n" not in str(info.value)
    text = BASE.replace("seed: 1 ", "seed: '" + "x" * 100000 + "' ", 1)
    with pytest.raises(DiagramError) as info:
        diagrams.load(text, name="c.yaml")
    assert len(str(info.value)) <= F.MAX_MESSAGE and "100,000 characters" in str(info.value)


def test_file_limits(tmp_path):
    big = tmp_path / "big.yaml"
    big.write_text(BASE + "\n#" + "x" * MAX_CHARS + "\n")
    with pytest.raises(DiagramError, match="KiB limit") as info:
        diagrams.load(big)
    assert info.value.line > 100
    bad = tmp_path / "latin1.yaml"
    bad.write_bytes(BASE.encode() + "\n# caf\xe9\n".encode("latin-1"))
    with pytest.raises(DiagramError, match="UTF-8") as info:
        diagrams.load(bad)
    assert info.value.line == BASE.count("\n") + 2
    with pytest.raises(OSError, match="not a regular file"):
        diagrams.load("/dev/zero")
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    t0 = time.perf_counter()
    with pytest.raises(OSError, match="not a regular file"):
        diagrams.load(fifo)  # never opened: opening a FIFO blocks until a writer comes
    assert time.perf_counter() - t0 < 1.0
    with pytest.raises(IsADirectoryError):
        diagrams.load(tmp_path)


def test_unknown_name_is_not_yaml_text():
    with pytest.raises(FileNotFoundError, match="no such file or shipped diagram") as info:
        diagrams.load("slip_avoidanc")
    assert "\n" not in str(info.value) and "slip_avoidance" in str(info.value)
    with pytest.raises(DiagramError):  # a one-line mapping is still YAML text
        diagrams.load("{duration: 1, blocks: {}}")


def test_size_caps():
    many = "\n".join(f"  c{i}: {{type: constant}}" for i in range(501))
    with pytest.raises(DiagramError, match="more than 500 entries"):
        diagrams.load(f"duration: 1\nblocks:\n{many}\n", name="m.yaml")
    fan = "mode.y -> " + ", ".join(["switch.mode"] * 6000)
    text = BASE.replace("  - mode.y -> pi.mode, switch.mode", "  - " + fan, 1)
    with pytest.raises(DiagramError, match="more than 5000 entries"):
        diagrams.load(text, name="f.yaml")


def test_log_too_large_refused_before_the_run(monkeypatch):
    d = diagrams.load("slip_avoidance").replace(duration=1e6)
    t0 = time.perf_counter()
    with pytest.raises(diagrams.LogTooLarge, match=r"GiB .*log_step") as info:
        diagrams.simulate(d)
    assert time.perf_counter() - t0 < 10 and "\n" not in str(info.value)
    assert isinstance(info.value, diagrams.SimulationError)
    monkeypatch.setenv("SLIPSIM_MAX_LOG_GIB", "1e-6")
    with pytest.raises(diagrams.LogTooLarge):
        diagrams.simulate(diagrams.load("slip_avoidance"), duration=1.0)


_HASH = textwrap.dedent("""\
    import hashlib, sys
    import numpy as np
    from slipsim import diagrams
    for seed in sys.argv[2:]:
        r = diagrams.simulate(diagrams.load(sys.argv[1]).replace(seed=int(seed)), duration=0.3)
        h = hashlib.sha256(r.t.tobytes())
        for n in sorted(r.signals):
            h.update(n.encode()); h.update(np.ascontiguousarray(r.signals[n]).tobytes())
        print(h.hexdigest())
""")


def _digest(r) -> str:
    h = hashlib.sha256(r.t.tobytes())
    for n in sorted(r.signals):
        h.update(n.encode())
        h.update(np.ascontiguousarray(r.signals[n]).tobytes())
    return h.hexdigest()


def test_same_file_and_seed_bit_identical_across_processes(tmp_path):
    """A noisy-sensor diagram (the sensor's own noise levels), seeds 3 and 7, here and in a new process."""
    noisy = diagrams.load("slip_avoidance").with_params({"sensor.std_f_t": 0.033, "sensor.std_tau": 6.7e-4})
    path = tmp_path / "noisy.yaml"
    path.write_text(noisy.to_yaml())
    here = [_digest(diagrams.simulate(diagrams.load(path).replace(seed=s), duration=0.3)) for s in (3, 7)]
    there = subprocess.run([sys.executable, "-c", _HASH, str(path), "3", "7"], capture_output=True,
                           text=True, check=True).stdout.split()
    assert here == there
    assert here[0] != here[1]  # the seed does reach the noise


@pytest.mark.slow
def test_fuzz_ten_thousand_mutants():
    rows = F.run_fuzz(10000, seed=0, jobs=2, timeout=10.0, sim_timeout=300.0)
    bad = [r for r in rows if r[3] not in ("rejected", "accepted_ran", "accepted_stopped")]
    print(F.table(rows))
    assert len(rows) == 10000
    assert not bad, bad[:20]
