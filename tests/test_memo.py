"""blocks/_memo.py: results kept in the cache are the computed bits, recomputed when stale.

The contact's k(ζ), ζ(k) and limit-surface tables are memoised so a warm start
imports neither scipy.optimize nor scipy.special/interpolate. A 1e-15 change of
k moves exp. 4's logs by 2e-5 of their peaks, so a hit must give the same bits
as the computation, over generated inputs.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from slipsim.blocks import _memo
from slipsim.blocks import _numba_cache as nc
from slipsim.blocks.paper.contact import pressure, tables


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A fresh cache directory and fresh in-process memos."""
    monkeypatch.setenv("SLIPSIM_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(nc, "_ROOT", None)
    monkeypatch.setattr(nc, "_ROOT_FROM", None)
    for f in (pressure._k_root, pressure._zeta_memo, tables._ls_table):
        f.cache_clear()
    yield tmp_path / "cache"
    for f in (pressure._k_root, pressure._zeta_memo, tables._ls_table):
        f.cache_clear()


def _zetas(n: int, seed: int) -> list[float]:
    rng = np.random.default_rng(seed)
    lo, hi = pressure.ZETA_HERTZ, pressure.ZETA_UNIFORM
    # uniform in the open range, plus values a few ulps from both ends
    return [float(z) for z in rng.uniform(lo, hi, n)] + [math.nextafter(lo, 1.0), math.nextafter(hi, 0.0)]


def _entries(cache, fn) -> list[str]:
    d = cache / "memo" / f"{fn.__module__}.{fn.__qualname__}"
    return sorted(os.listdir(d)) if d.exists() else []


def test_hits_are_the_computed_bits(cache):
    zs = _zetas(40, seed=18)
    computed = [pressure._k_root.uncached(z) for z in zs]
    first = [pressure.k_from_zeta(z) for z in zs]  # misses: computed, stored
    assert len(_entries(cache, pressure._k_root.uncached)) == len(set(zs))
    pressure._k_root.cache_clear()
    again = [pressure.k_from_zeta(z) for z in zs]  # read from the files
    for c, a, b in zip(computed, first, again):
        assert c == a == b or (math.isinf(c) and math.isinf(b))
    # and the round trip zeta(k(z)) = z still holds
    for z, k in zip(zs, again):
        assert math.isinf(k) or abs(pressure.zeta_from_k(k) - z) < 1e-12


def test_table_hit_is_bitwise_and_read_only(cache):
    rng = np.random.default_rng(5)
    for k in [2.0, math.inf, *map(float, rng.uniform(2.0, 40.0, 2))]:
        direct = tables._ls_table.uncached(k)
        tables._ls_table(k)
        tables._ls_table.cache_clear()
        hit = tables._ls_table(k)
        assert len(hit) == len(direct)
        for a, b in zip(direct, hit):
            if isinstance(a, np.ndarray):
                assert a.tobytes() == b.tobytes() and not b.flags.writeable
            else:
                assert type(b) is float and a == b


def test_stale_entries_are_recomputed_and_removed(cache, monkeypatch):
    import scipy.optimize

    z = 0.61
    k = pressure.k_from_zeta(z)
    (old,) = _entries(cache, pressure._k_root.uncached)
    calls = []
    brentq = scipy.optimize.brentq
    monkeypatch.setattr(scipy.optimize, "brentq", lambda *a, **kw: calls.append(1) or brentq(*a, **kw))
    pressure._k_root.cache_clear()
    assert pressure.k_from_zeta(z) == k and calls == []  # a hit: no root finding
    # the source changed (another stamp): the entry is not read but recomputed, and replaced
    monkeypatch.setattr(_memo, "_stamp", lambda fn: "0" * 24)
    pressure._k_root.cache_clear()
    assert pressure.k_from_zeta(z) == k and calls == [1]
    assert _entries(cache, pressure._k_root.uncached) == ["0" * 24 + "-" + old.split("-", 1)[1]]


def test_a_corrupt_or_foreign_entry_is_recomputed(cache):
    z = 0.63
    k = pressure.k_from_zeta(z)
    (name,) = _entries(cache, pressure._k_root.uncached)
    path = cache / "memo" / "slipsim.blocks.paper.contact.pressure._k_root" / name
    for junk in (b"not a zip", b"PK\x03\x04 truncated", b""):
        path.write_bytes(junk)
        pressure._k_root.cache_clear()
        assert pressure.k_from_zeta(z) == k
    # a pickled object (code) in the entry is refused, not executed
    np.savez(path.with_suffix(""), f0=np.array([object()], dtype=object), tuple=np.bool_(False))
    pressure._k_root.cache_clear()
    assert pressure.k_from_zeta(z) == k


def test_unusable_cache_still_computes(tmp_path, monkeypatch):
    planted = tmp_path / "shared"
    planted.mkdir()
    os.chmod(planted, 0o777)
    monkeypatch.setenv("SLIPSIM_CACHE_DIR", str(planted))
    monkeypatch.setattr(nc, "_ROOT", None)
    monkeypatch.setattr(nc, "_ROOT_FROM", None)
    pressure._k_root.cache_clear()
    try:
        assert pressure.k_from_zeta(0.6) == pressure._k_root.uncached(0.6)
        assert os.listdir(planted) == []  # nothing written where others can write
    finally:
        pressure._k_root.cache_clear()


def test_bad_arguments_and_results_are_refused():
    with pytest.raises(TypeError, match="numbers"):
        _memo._key(("0.5",))
    with pytest.raises(TypeError, match="floats or float arrays"):
        _memo._pack(("x",))
    with pytest.raises(TypeError, match="float64"):
        _memo._pack((np.arange(3),))
    with pytest.raises(TypeError, match="module-level"):
        _memo.disk_memo(lambda x: x)


def test_warm_start_imports_no_root_finder(tmp_path):
    """The second process finds k(ζ), ζ(k) and the tables in the memo: no scipy.optimize/special/interpolate."""
    code = ("import sys; from slipsim import diagrams; diagrams.load('paper/exp1_big_resin'); "
            "print(sorted(m for m in ('scipy.optimize', 'scipy.special', 'scipy.interpolate') if m in sys.modules))")
    env = dict(os.environ, SLIPSIM_CACHE_DIR=str(tmp_path / "c"))
    first = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    second = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert "scipy.optimize" in first.stdout
    assert second.stdout.strip() == "[]"


def test_a_write_leaves_another_writers_temporary_alone(cache, monkeypatch):
    """Cleaning old entries must not delete a concurrent process's half-written file
    (its rename would fail and the entry be lost)."""
    pressure.k_from_zeta(0.62)
    folder = cache / "memo" / f"{pressure._k_root.uncached.__module__}.{pressure._k_root.uncached.__qualname__}"
    tmp = folder / ".entry.12345.abcd.tmp"
    tmp.write_bytes(b"half")
    monkeypatch.setattr(_memo, "_stamp", lambda fn: "1" * 24)  # a write that cleans older entries
    pressure._k_root.cache_clear()
    pressure.k_from_zeta(0.62)
    assert tmp.exists()


@pytest.mark.parametrize("memoised", [pressure._k_root, pressure._zeta_memo, tables._ls_table])
def test_the_prune_computes_the_writers_stamp(memoised):
    """The prune judges a memo folder by its name alone: the stamp must be the one the entries were written under."""
    fn = memoised.uncached
    assert _memo.folder_stamp(f"{fn.__module__}.{fn.__qualname__}") == _memo._stamp(fn)
    assert _memo.folder_stamp("slipsim.no_such_module.f") is None
    assert _memo.folder_stamp("numpy.linalg.norm") is None  # not slipsim's: never judged fresh


def test_cache_prune_and_info_cover_the_memo(cache, capsys):
    """`slipsim cache info` counts the memo, `prune` removes its stale entries and dead writers'
    temporaries (a live writer's stays) and bounds it with the compiled code's LRU; a hit touches its entry."""
    from slipsim.cli import main

    fn = pressure._k_root.uncached
    zs = (0.6, 0.61, 0.62)
    ks = [pressure.k_from_zeta(z) for z in zs]
    folder = _memo.memo_dir(fn)
    fresh = set(os.listdir(folder))
    stamp, size = _memo._stamp(fn), sum((folder / n).stat().st_size for n in fresh)
    stale = folder / f"{'0' * 24}-{'1' * 24}.npz"
    stale.write_bytes((folder / min(fresh)).read_bytes())
    young = folder / f".{stamp}-{'2' * 24}.npz.4242.0123456789ab.tmp"
    dead = folder / f".{stamp}-{'3' * 24}.npz.4243.0123456789ab.tmp"
    for p, age in ((young, 60.0), (dead, 2 * 3600.0)):
        p.write_bytes(b"half")
        os.utime(p, (p.stat().st_mtime - age,) * 2)
    gone = cache / "memo" / "slipsim.no_such_module.f"
    gone.mkdir()
    (gone / f"{stamp}-{'4' * 24}.npz").write_bytes(b"x")

    assert main(["cache", "info"]) == 0
    out = capsys.readouterr().out
    assert f"memoised results (memo/): 3 ({size / 2**20:.1f} MiB)" in out
    assert "1 abandoned temporary" in out and "1 stale stamp" in out and "module gone" in out
    rep = nc.prune()
    assert (rep.memo_entries, rep.memo_bytes) == (3, size)
    assert set(os.listdir(folder)) == fresh | {young.name} and not gone.exists()

    # a hit touches its entry; the least recently used entry goes first under the size bound
    names = {z: f"{stamp}-{_memo._key((z,))}.npz" for z in zs}
    for i, z in enumerate(zs):
        os.utime(folder / names[z], (1e9 + i, 1e9 + i))
    pressure._k_root.cache_clear()
    assert pressure.k_from_zeta(zs[0]) == ks[0] and (folder / names[zs[0]]).stat().st_mtime > 1e9 + 10
    rep = nc.prune(limit=size - 1)
    assert rep.reasons == {"size bound": 1} and not (folder / names[zs[1]]).exists()
    assert rep.memo_entries == 2 and young.exists()
