"""The compiled-code cache cleans up after itself (blocks/_cache_clean.py).

Stale trees are generated (seeded): every kind of stale file next to fresh
entries, links pointing outside, concurrent pruners and writers. What must
survive is known by construction; what lies outside the cache must be untouched.
"""

from __future__ import annotations

import os
import pickle
import random
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from slipsim.blocks import _cache_clean as cc
from slipsim.blocks import _numba_cache as nc

VERSION = "0.99.0"
CURRENT = "numba-0.99.0-py3.11"


def _index(stamp: str, data_names: list[str], version: str = VERSION) -> bytes:
    """An index file as numba writes it: pickle(version) + pickle((stamp, overloads))."""
    overloads = {(("float64", i), ("cpu", "x86")): d for i, d in enumerate(data_names)}
    return pickle.dumps(version, protocol=-1) + pickle.dumps((stamp, overloads), protocol=-1)


class Tree:
    """A generated cache directory and the set of paths that must survive a prune."""

    def __init__(self, base: Path, seed: int, now: float):
        self.rng = random.Random(seed)
        self.root = base / "cache"
        self.outside = base / "outside"
        self.now = now
        self.keep: set[Path] = set()
        self.stamps: dict[str, str | None] = {}
        self.memo_stamps: dict[str, str | None] = {}
        self.outside.mkdir()
        (self.outside / "precious").write_bytes(b"x" * 10)
        (self.outside / "dir").mkdir()
        (self.outside / "dir" / "precious").write_bytes(b"y")
        (self.outside / "old.tmp").write_bytes(b"z")
        os.utime(self.outside / "old.tmp", (now - 1e6, now - 1e6))
        self.root.mkdir(mode=0o700)
        self._fill()

    def file(self, path: Path, data: bytes, age: float = 0.0, keep: bool = False) -> Path:
        path.write_bytes(data)
        os.utime(path, (self.now - age, self.now - age))
        if keep:
            self.keep.add(path)
        return path

    def _fill(self) -> None:
        r, v = self.rng, self.root / CURRENT
        v.mkdir()
        for i in range(r.randint(2, 5)):
            name = f"slipsim.m{i}"
            exists = r.random() < 0.75
            self.stamps[name] = f"{r.getrandbits(128):032x}" if exists else None
            m = v / name
            m.mkdir()
            for j in range(r.randint(0, 6)):
                self._entry(m, f"m{i}.f{j}-{r.randint(1, 999)}.py311", self.stamps[name])
            if r.random() < 0.5:
                self.file(m / f".x.nbi.{r.getrandbits(32)}.tmp", b"t", age=10.0, keep=exists)  # a writer at work
            if r.random() < 0.5:
                self.file(m / f"y.nbc.tmp.{r.getrandbits(32):x}", b"t", age=2 * cc.TMP_AGE_S)  # a dead writer
            if r.random() < 0.5:
                (m / "link").symlink_to(self.outside / "precious")
            if r.random() < 0.5:
                (m / "dirlink").symlink_to(self.outside / "dir")
            if r.random() < 0.3:
                (m / "sub").mkdir()
                (m / "sub" / "f").write_bytes(b"s")
        if r.random() < 0.5:
            (v / "modlink").symlink_to(self.outside)
        for old in ("numba-0.57.0-py3.11", "numba-0.99.0-py3.9", "numba-0123abcd"):
            if r.random() < 0.7:
                (self.root / old / "slipsim.m0").mkdir(parents=True)
                (self.root / old / "slipsim.m0" / "a.nbi").write_bytes(b"old")
        if r.random() < 0.5:
            (self.root / "numba-evil").symlink_to(self.outside / "dir")
        self.file(self.root / "slipsim_loop_feed.py", b"")
        self.file(self.root / "notes.txt", b"the user's", keep=True)  # not a name slipsim makes: left alone
        if r.random() < 0.15:
            (self.root / cc.MEMO).symlink_to(self.outside / "dir")  # a link where the memo belongs: removed
        else:
            self._memo(self.root / cc.MEMO)

    def _hex(self) -> str:
        return f"{self.rng.getrandbits(96):024x}"

    def _memo(self, memo: Path) -> None:
        """memo/<module>.<function>/<stamp>-<key>.npz entries: fresh, stale, temporaries, foreign files."""
        r = self.rng
        memo.mkdir()
        for i in range(r.randint(1, 4)):
            name = f"slipsim.m{i}.f{i}"
            exists = r.random() < 0.75
            stamp = self.memo_stamps[name] = self._hex() if exists else None
            f = memo / name
            f.mkdir()
            for _ in range(r.randint(0, 6)):
                fresh = exists and r.random() < 0.6
                entry = f"{stamp if fresh else self._hex()}-{self._hex()}.npz"
                self.file(f / entry, bytes(r.randint(50, 400)), r.uniform(0, 1e5), fresh)
            if r.random() < 0.5:  # another process writing now: must survive (its rename would fail)
                self.file(f / f".{self._hex()}-{self._hex()}.npz.{r.randint(2, 99999)}.{r.getrandbits(48):012x}.tmp",
                          b"half", age=r.uniform(0, 0.9 * cc.TMP_AGE_S), keep=exists)
            if r.random() < 0.5:  # a writer that died
                self.file(f / f".e.npz.1.{r.getrandbits(48):012x}.tmp", b"dead", age=r.uniform(1.1, 50) * cc.TMP_AGE_S)
            if r.random() < 0.3:
                self.file(f / f"{self._hex()}.npz", b"not an entry's name")
            if r.random() < 0.3:
                (f / "link.npz").symlink_to(self.outside / "precious")
            if r.random() < 0.2:
                (f / "sub").mkdir()
                (f / "sub" / "x").write_bytes(b"s")
        if r.random() < 0.3:
            self.file(memo / "stray", b"a file where function folders belong")
        if r.random() < 0.3:
            (memo / "slipsim.m9.link").symlink_to(self.outside / "dir")

    def _entry(self, m: Path, base: str, stamp: str | None) -> None:
        r = self.rng
        n = r.randint(1, 3)
        names = [f"{base}.{k}.nbc" for k in range(1, n + 1)]
        kind = r.choice(["fresh", "fresh", "stale", "version", "garbage"]) if stamp else "stale"
        fresh = kind == "fresh"
        age = r.uniform(0, 1e5)
        if kind == "garbage":
            self.file(m / f"{base}.nbi", bytes(r.getrandbits(8) for _ in range(r.randint(0, 64))), age)
        else:
            st = stamp if kind in ("fresh", "version") else f"{r.getrandbits(64):x}"
            self.file(m / f"{base}.nbi", _index(st, names, VERSION if kind != "version" else "0.1"), age, fresh)
        for d in names[: r.randint(0, n)] if r.random() < 0.3 else names:  # some data files missing
            self.file(m / d, bytes(r.randint(10, 200)), age, fresh)
        for k in range(n + 1, n + 1 + r.randint(0, 2)):  # numbered past the index: orphans
            self.file(m / f"{base}.{k}.nbc", b"o" * 7, age)

    def prune(self, **kw) -> cc.CacheReport:
        kw.setdefault("memo_stamp_of", self.memo_stamps.get)
        return cc.prune(self.root, CURRENT, version=VERSION, stamp_of=self.stamps.get, now=self.now, **kw)

    def files(self) -> set[Path]:
        out = set()
        for dirpath, dirnames, filenames in os.walk(self.root):  # os.walk does not follow links
            out.update(Path(dirpath) / f for f in filenames + [d for d in dirnames
                                                               if (Path(dirpath) / d).is_symlink()])
        return out

    def outside_intact(self) -> bool:
        return ((self.outside / "precious").read_bytes() == b"x" * 10
                and (self.outside / "dir" / "precious").read_bytes() == b"y"
                and (self.outside / "old.tmp").exists())


SEEDS = range(6)


@pytest.mark.parametrize("seed", SEEDS)
def test_prune_keeps_exactly_the_fresh_entries(tmp_path, seed):
    t = Tree(tmp_path, seed, time.time())
    before = t.files()
    dry = t.prune(dry_run=True)
    assert t.files() == before  # a dry run removes nothing
    rep = t.prune()
    assert t.files() == t.keep
    assert t.outside_intact()
    assert (rep.removed_files, rep.reasons) == (dry.removed_files, dry.reasons)
    assert rep.kept_bytes == sum(p.stat().st_size for p in t.keep
                                 if p.suffix in (".nbi", ".nbc", ".npz"))
    memo = [p for p in t.keep if p.suffix == ".npz"]
    assert (rep.memo_entries, rep.memo_bytes) == (len(memo), sum(p.stat().st_size for p in memo))
    assert rep.kept_entries == rep.memo_entries + sum(p.suffix == ".nbi" for p in t.keep)
    again = t.prune()
    assert again.removed_files == 0 and t.files() == t.keep  # idempotent


@pytest.mark.parametrize("seed", SEEDS)
def test_size_bound_drops_least_recently_used_whole_entries(tmp_path, seed):
    t = Tree(tmp_path, 100 + seed, time.time())
    full = t.prune()
    limit = int(full.kept_bytes * t.rng.uniform(0.2, 0.9))
    used = {p: p.stat().st_mtime for p in t.keep if p.suffix in (".nbi", ".npz")}
    rep = t.prune(limit=limit)
    assert rep.kept_bytes <= limit
    left = t.files()
    assert left <= t.keep and t.outside_intact()
    indexes = {p for p in t.keep if p.suffix in (".nbi", ".npz")}  # one LRU over compiled and memo entries
    kept_idx = {p for p in left if p.suffix in (".nbi", ".npz")}
    dropped = indexes - kept_idx
    for p in (p for p in kept_idx if p.suffix == ".nbi"):  # no half entries: an index keeps all its data files
        prefix = p.name[: -len(".nbi")]
        assert {d for d in t.keep if d.parent == p.parent and d.name.startswith(prefix + ".")} <= left
    for p in left:
        if p.suffix == ".nbc":
            assert p.with_name(p.name.rsplit(".", 2)[0] + ".nbi") in left
    if dropped and kept_idx:  # least recently used first
        assert max(used[p] for p in dropped) <= min(used[p] for p in kept_idx)


def test_concurrent_pruners_and_a_writer(tmp_path):
    t = Tree(tmp_path, 7, time.time())
    m = t.root / CURRENT / "slipsim.live"
    m.mkdir()
    t.stamps["slipsim.live"] = "live"
    errors: list[BaseException] = []

    def writer():
        for k in range(200):  # numba's way: index first, then data, each by rename
            base = f"live.f{k}-1.py311"
            for name, data in ((base + ".nbi", _index("live", [base + ".1.nbc"])), (base + ".1.nbc", b"d")):
                tmp = m / f"{name}.tmp.{k}"
                tmp.write_bytes(data)
                os.replace(tmp, m / name)

    def pruner():
        try:
            for _ in range(5):
                t.prune()
        except BaseException as exc:  # pragma: no cover - the failure this test looks for
            errors.append(exc)

    threads = [threading.Thread(target=writer)] + [threading.Thread(target=pruner) for _ in range(3)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert errors == []
    t.prune()
    live = {p for p in t.files() if p.parent == m}
    assert len(live) == 400  # every finished entry of the writer survives
    assert t.files() - live == t.keep and t.outside_intact()


def test_index_is_read_without_unpickling():
    class Boom:
        def __reduce__(self):
            return (os.system, ("echo should-not-run",))

    raw = pickle.dumps(VERSION, protocol=-1) + pickle.dumps(("s", {Boom(): "a.1.nbc"}), protocol=-1)
    assert cc.read_index(raw) == (VERSION, "s", ["a.1.nbc"])
    assert cc.read_index(raw[:7]) is None
    assert cc.read_index(b"") is None


def test_reads_numba_s_real_index_and_current_stamp():
    """Against numba's own writer: a real kernel's index carries the module's current stamp."""
    import numba

    from slipsim.blocks.paper.pi import pi_s
    from slipsim.diagrams._calls import kernel_address

    kernel_address(pi_s(dt=0.002).kernel.output)
    folder = nc.numba_dir() / "slipsim.blocks.paper.pi"
    infos = [cc.read_index(p.read_bytes()) for p in folder.glob("*.nbi")]
    stamp = nc.module_stamp("slipsim.blocks.paper.pi")
    fresh = [i for i in infos if i and i[1] == stamp]
    assert fresh and all(i[0] == numba.__version__ for i in fresh)
    assert all((folder / d).is_file() for i in fresh for d in i[2])
    assert nc.module_stamp("slipsim.no_such_module") is None and nc.module_stamp("os") is None


@pytest.mark.parametrize("value", ["abc", "0", "-5", "nan"])
def test_bad_size_bound_is_one_line(monkeypatch, value):
    monkeypatch.setenv("SLIPSIM_CACHE_MAX_MB", value)
    with pytest.raises(ValueError, match="SLIPSIM_CACHE_MAX_MB") as e:
        cc.max_bytes()
    assert "\n" not in str(e.value)


def test_max_bytes_setting(monkeypatch):
    monkeypatch.setenv("SLIPSIM_CACHE_MAX_MB", "1.5")
    assert cc.max_bytes() == int(1.5 * 2**20)
    monkeypatch.delenv("SLIPSIM_CACHE_MAX_MB")
    assert cc.max_bytes() == cc.DEFAULT_MAX_BYTES


def test_clear_stays_inside(tmp_path):
    t = Tree(tmp_path, 3, time.time())
    rep = cc.clear(t.root)
    assert t.root.is_dir() and list(t.root.iterdir()) == [] and rep.removed_files > 0
    assert t.outside_intact()


_CHILD = """
import os, sys
from slipsim.blocks.paper.pi import pi_s
from slipsim.diagrams._calls import kernel_address
kernel_address(pi_s(dt=0.002).kernel.output)
"""


def test_automatic_prune_at_exit_and_touch_on_load(tmp_path):
    """A process prunes its cache when it exits (once a period); loading an entry touches its index."""
    import shutil

    from slipsim.blocks.paper.pi import pi_s
    from slipsim.diagrams._calls import kernel_address

    kernel_address(pi_s(dt=0.002).kernel.output)  # in this process's cache: the children load it
    root = tmp_path / "c"
    root.mkdir(mode=0o700)
    folder = root / nc.numba_dir().name / "slipsim.blocks.paper.pi"
    shutil.copytree(nc.numba_dir() / "slipsim.blocks.paper.pi", folder)
    idx = sorted(folder.glob("*.nbi"))
    for p in idx:
        os.utime(p, (1e9, 1e9))
    stale = folder / "gone.f-1.py311.nbi"
    stale.write_bytes(_index("old", []))
    (root / ".pruned").write_bytes(b"")
    os.utime(root / ".pruned", (1e9, 1e9))  # the last prune is long ago
    env = {**os.environ, "SLIPSIM_CACHE_DIR": str(root)}
    subprocess.run([sys.executable, "-c", _CHILD], env=env, check=True, timeout=600)
    assert not stale.exists() and (root / ".pruned").stat().st_mtime > 1e9 + 1
    # the loaded entry was touched (stale copies from this process's cache may be pruned)
    assert any(p.stat().st_mtime > 1e9 + 1 for p in idx if p.exists())
    stale.write_bytes(_index("old", []))
    subprocess.run([sys.executable, "-c", _CHILD], env=env, check=True, timeout=600)
    assert stale.exists()  # pruned recently: not again within the period


def test_cli_cache_info_prune_clear(tmp_path, capsys, monkeypatch):
    from slipsim.cli import main

    root = tmp_path / "c"
    monkeypatch.setenv("SLIPSIM_CACHE_DIR", str(root))
    monkeypatch.setattr(nc, "_ROOT", None)
    monkeypatch.setattr(nc, "_ROOT_FROM", None)
    v = nc.numba_dir() / "slipsim.no_such_module"
    v.mkdir(parents=True)
    (v / "a.nbi").write_bytes(_index("x", []))
    assert main(["cache"]) == 0
    out = capsys.readouterr().out
    assert str(root) in out and "would remove: 1 files" in out and "module gone" in out
    assert (v / "a.nbi").exists()
    assert main(["cache", "prune"]) == 0
    assert "removed 1 files" in capsys.readouterr().out and not v.exists()
    (root / "x").write_bytes(b"1")
    assert main(["cache", "clear"]) == 0
    assert list(root.iterdir()) == []
    assert main(["cache", "prune", "--max-mb", "-1"]) == 2
    assert "--max-mb" in capsys.readouterr().err


@pytest.mark.parametrize("seed", SEEDS[:2])
def test_without_memo_rule_the_memo_is_left_alone(tmp_path, seed):
    t = Tree(tmp_path, 200 + seed, time.time())
    memo = {p for p in t.files() if cc.MEMO in p.relative_to(t.root).parts[:1]}
    rep = t.prune(memo_stamp_of=None)
    assert memo <= t.files() and rep.memo_entries == 0
