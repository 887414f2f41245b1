"""The batched maps' margins equal single-point analysis at random grid points.

The maps bracket each crossover on a coarse grid and solve it on the exact
response; ``analyze_loop`` does the same on a finer grid. They must agree at
random points of both maps (crossovers anywhere, the Nyquist frequency included).
"""

import math
import warnings

import numpy as np
import pytest

from slipsim import diagrams
from slipsim.analysis.linear import operating_point as opm
from slipsim.analysis.linear import robustness as rb
from slipsim.analysis.linear.linearize import linearize_diagram
from slipsim.analysis.linear.loops import analyze_loop

warnings.simplefilter("ignore")


@pytest.fixture(scope="module")
def hold():
    return opm.hold_point(diagrams.load("slip_avoidance"), f_n=1.0, l_cog=0.002, t=12.0)


def _check_gain_map(d, op, n, seed):
    rng = np.random.default_rng(seed)
    kp = np.sort(rng.uniform(0.25, 40.0, n))
    ki = np.sort(rng.uniform(0.5, 200.0, n))
    m = rb.gain_map(d, op, kp, ki, progress=False)
    types = rb.types_of(d)
    checked = off_nyquist = 0
    for i, j in enumerate(rng.permutation(n)):  # n random (k_p, k_i) pairs of the grid
        dd = d.with_params({"pi.k_p": float(kp[i]), "pi.k_i": float(ki[j])})
        r = analyze_loop(linearize_diagram(dd, op), "f_ref", types=types)
        assert m["stable"][i, j] == r.margins["stable"]
        if not math.isfinite(r.margins["gm"]):
            assert not math.isfinite(m["gm"][i, j])
            continue
        assert m["gm"][i, j] == pytest.approx(r.margins["gm"], rel=5e-3), (kp[i], ki[j])
        if math.isfinite(r.margins["pm"]):
            assert m["pm"][i, j] == pytest.approx(r.margins["pm"], abs=0.05)
        checked += 1
        off_nyquist += r.margins["w_pc"] < 0.99 * math.pi / r.L.dt
    return checked, off_nyquist


def _check_cd_map(d, op, n, seed):
    rng = np.random.default_rng(seed)
    k = np.exp(rng.uniform(math.log(1.0), math.log(300.0), n))
    z = np.exp(rng.uniform(math.log(20.0), math.log(2500.0), n))
    p = np.exp(rng.uniform(math.log(2.0), math.log(15.0), n))
    types = rb.types_of(d)
    checked = 0
    for a, b, c in zip(k, z, p):  # one point per map: random triples, no shared grid
        cm = rb.cd_map(d, op, [a], [b], [c], progress=False)
        dd = d.with_params({"cd.k_cd": float(a), "cd.z_cd": float(b), "cd.p_cd": float(c)})
        gms = [analyze_loop(linearize_diagram(dd, op, kinks=kk), "omega_hat", types=types, kinks=kk).margins["gm"]
               for kk in ("plus", "minus")]
        ref = min(gms)
        if math.isfinite(ref):
            assert cm["gm"][0, 0, 0] == pytest.approx(ref, rel=5e-3), (a, b, c)
            checked += 1
    return checked


def test_gain_map_gain_margins_equal_analyze_loop(hold):
    checked, off = _check_gain_map(*hold, n=10, seed=1)
    assert checked >= 5 and off >= 1


def test_cd_map_gain_margins_equal_analyze_loop(hold):
    assert _check_cd_map(*hold, n=4, seed=2) >= 3


@pytest.mark.slow
def test_maps_at_100_random_points_each(hold):
    d, op = hold
    checked, off = _check_gain_map(d, op, n=100, seed=11)
    assert checked >= 50 and off >= 5
    assert _check_cd_map(d, op, n=100, seed=12) >= 50
    # a heavier object (5 N hold): the crossovers move
    d5, op5 = opm.hold_point(diagrams.load("slip_avoidance"), f_n=5.0, l_cog=0.002, t=12.0)
    checked, _ = _check_gain_map(d5, op5, n=40, seed=13)
    assert checked >= 20
