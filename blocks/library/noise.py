"""Counter-based Gaussian noise: the same (seed, sample, channel) gives the same number.

The tactile sensor block (and anything else that needs reproducible noise) draws
its samples from a *counter-based* generator instead of a stateful one: sample
``k`` of channel ``j`` is a pure function of ``(seed, k, j)``. So a run gives
bit-identical noise whether the block is stepped by python-control, by the
compiled multi-rate simulator or in a batch, in whatever order channels are
read, and a block's only noise state is its sample index ``k``.

The hash is SplitMix64 (Steele, Lea, Flood, *Fast splittable pseudorandom number
generators*, OOPSLA 2014; the finaliser of Java's ``SplittableRandom``), chained
over the three integers; two 53-bit uniforms from it feed the Box–Muller
transform.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["splitmix64", "uniform01", "gauss"]

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_TWO_M53 = 1.0 / 9007199254740992.0  # 2**-53


@njit(cache=True, error_model="numpy")
def splitmix64(x):
    """SplitMix64 finaliser of ``x`` (uint64 -> uint64, wrapping arithmetic)."""
    z = np.uint64(x) + _GOLDEN
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@njit(cache=True, error_model="numpy")
def uniform01(seed, k, channel, j):
    """Uniform number in the open interval (0, 1) for (seed, sample k, channel, draw j).

    ``seed``, ``k``, ``channel`` and ``j`` are non-negative integers (floats holding
    integers are accepted: block states and parameters are float64).
    """
    h = splitmix64(np.uint64(np.int64(seed)))
    h = splitmix64(h ^ np.uint64(np.int64(k)))
    h = splitmix64(h ^ (np.uint64(np.int64(channel)) * np.uint64(2) + np.uint64(np.int64(j))))
    return (float(h >> _S11) + 0.5) * _TWO_M53


@njit(cache=True, error_model="numpy")
def gauss(seed, k, channel):
    """Standard normal sample N(0, 1) for (seed, sample index k, channel).

    Box–Muller on two independent uniforms of the counter-based hash; a pure
    function, so the same arguments always give the same value.
    """
    u1 = uniform01(seed, k, channel, 0)
    u2 = uniform01(seed, k, channel, 1)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)
