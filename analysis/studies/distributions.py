"""Named, seeded parameter distributions for studies: ``'slider.mu=normal(0.7,0.05)'``.

A specification is ``KEY=NAME(a,b,...)`` with numbers only (parsed, never
evaluated). The draws of a parameter come from their own stream, seeded by the
study seed and the parameter's key, so the same study seed gives the same
values whatever else varies, in any process, and a study of n samples is the
first n samples of a larger one with the same seed.

===========================  ==============================================
``normal(mean, std)``        Gaussian
``truncnormal(m, s, lo, hi)`` Gaussian restricted to [lo, hi] (rejection)
``uniform(lo, hi)``          uniform on [lo, hi)
``loguniform(lo, hi)``       log-uniform on [lo, hi), 0 < lo < hi
``lognormal(median, gsd)``   log-normal: median and geometric std (> 1)
``triangular(lo, mode, hi)`` triangular
``choice(v1, v2, ...)``      one of the values, equally likely
``const(v)``                 always v
===========================  ==============================================
"""

from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass

import numpy as np

__all__ = ["Distribution", "parse_vary", "DISTRIBUTIONS"]

_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_SPEC = re.compile(r"^\s*([^=\s]+)\s*=\s*([a-z_]+)\s*\((.*)\)\s*$")

# name -> (argument names, support(args) -> (low, high))
DISTRIBUTIONS = {
    "normal": (("mean", "std"), lambda a: (-math.inf, math.inf)),
    "truncnormal": (("mean", "std", "low", "high"), lambda a: (a[2], a[3])),
    "uniform": (("low", "high"), lambda a: (a[0], a[1])),
    "loguniform": (("low", "high"), lambda a: (a[0], a[1])),
    "lognormal": (("median", "gsd"), lambda a: (0.0, math.inf)),
    "triangular": (("low", "mode", "high"), lambda a: (a[0], a[2])),
    "choice": ((), lambda a: (min(a), max(a))),
    "const": (("value",), lambda a: (a[0], a[0])),
}


@dataclass(frozen=True)
class Distribution:
    """One varied parameter: ``key`` (``block.param[...]``), distribution name and arguments."""

    key: str
    name: str
    args: tuple[float, ...]

    @property
    def text(self) -> str:
        return f"{self.key}={self.name}({','.join(f'{a:g}' for a in self.args)})"

    def support(self) -> tuple[float, float]:
        """The smallest interval holding every draw."""
        return DISTRIBUTIONS[self.name][1](self.args)

    def bounded(self) -> bool:
        lo, hi = self.support()
        return math.isfinite(lo) and math.isfinite(hi)

    def rng(self, study_seed: int) -> np.random.Generator:
        """This parameter's own stream: seeded by the study seed and the key."""
        key = int.from_bytes(hashlib.sha256(self.key.encode()).digest()[:8], "little")
        return np.random.default_rng(np.random.SeedSequence([int(study_seed), key]))

    def draw(self, n: int, study_seed: int) -> np.ndarray:
        """``n`` draws (float64), reproducible from ``study_seed``.

        Drawn one after the other from the stream, so the first ``m`` of ``n``
        draws are the draws of a study of ``m`` samples.
        """
        g = self.rng(study_seed)
        a = self.args
        if self.name == "normal":
            return a[0] + a[1] * g.standard_normal(n)
        if self.name == "truncnormal":
            out = np.empty(n)
            for i in range(n):  # rejection, one draw at a time: prefix-stable
                while True:
                    v = a[0] + a[1] * g.standard_normal()
                    if a[2] <= v <= a[3]:
                        out[i] = v
                        break
            return out
        if self.name == "uniform":
            return a[0] + (a[1] - a[0]) * g.random(n)
        if self.name == "loguniform":
            return np.exp(math.log(a[0]) + (math.log(a[1]) - math.log(a[0])) * g.random(n))
        if self.name == "lognormal":
            return a[0] * np.exp(math.log(a[1]) * g.standard_normal(n))
        if self.name == "triangular":
            return np.array([g.triangular(a[0], a[1], a[2]) for _ in range(n)])
        if self.name == "choice":
            return np.asarray(a, dtype=float)[g.integers(0, len(a), n)]
        return np.full(n, a[0])  # const


def parse_vary(text: str) -> Distribution:
    """``'KEY=NAME(a,b,...)'`` -> :class:`Distribution`; ValueError (one line) if malformed."""
    m = _SPEC.match(text) if isinstance(text, str) else None
    if not m:
        raise ValueError(f"--vary '{text}': expected KEY=DIST(ARGS), e.g. 'slider.mu=normal(0.7,0.05)'")
    key, name, argtext = m.group(1), m.group(2), m.group(3)
    if name not in DISTRIBUTIONS:
        raise ValueError(f"--vary '{text}': unknown distribution '{name}' (known: {', '.join(DISTRIBUTIONS)})")
    parts = [p.strip() for p in argtext.split(",")] if argtext.strip() else []
    if any(not re.fullmatch(_NUM, p) for p in parts):
        raise ValueError(f"--vary '{text}': arguments must be numbers, got '{argtext}'")
    args = tuple(float(p) for p in parts)
    names = DISTRIBUTIONS[name][0]
    if name == "choice":
        if not args:
            raise ValueError(f"--vary '{text}': choice needs at least one value")
    elif len(args) != len(names):
        raise ValueError(f"--vary '{text}': {name} takes {len(names)} arguments ({', '.join(names)}), got {len(args)}")
    problem = _check_args(name, args)
    if problem:
        raise ValueError(f"--vary '{text}': {problem}")
    return Distribution(key, name, args)


def _check_args(name: str, a: tuple[float, ...]) -> str:
    if not all(math.isfinite(x) for x in a):
        return "arguments must be finite"
    if name in ("normal", "truncnormal") and a[1] <= 0:
        return "std must be > 0"
    if name == "truncnormal":
        if not a[2] < a[3]:
            return "low must be < high"
        # rejection must terminate: the interval must carry some probability
        z = (max(abs(a[2] - a[0]), abs(a[3] - a[0]))) / a[1]
        if (a[2] - a[0]) / a[1] > 6 or (a[0] - a[3]) / a[1] > 6 or z > 1e6:
            return "the interval [low, high] is more than 6 std from the mean"
    if name in ("uniform", "loguniform") and not a[0] < a[1]:
        return "low must be < high"
    if name == "loguniform" and a[0] <= 0:
        return "loguniform needs low > 0"
    if name == "lognormal" and (a[0] <= 0 or a[1] <= 1):
        return "lognormal needs median > 0 and gsd > 1"
    if name == "triangular" and not (a[0] <= a[1] <= a[2] and a[0] < a[2]):
        return "triangular needs low <= mode <= high, low < high"
    return ""
