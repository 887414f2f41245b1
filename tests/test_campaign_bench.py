"""The campaign's bench as a diagram (bench_load + slider + sensor) run by the batch API.

Checked against the reference RK4 loop of analysis/paper/campaign.py (bench="rk4",
an integration that does not go through the diagram simulator) over generated
designs of every kind (ramps, reversals, breakaway steps, vibrations; near
translations and pure twists), noiseless; and the bench_load block against its
formulas at hand-computed instants.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from slipsim.analysis.paper.campaign import KINDS, bench_diagram, design_campaign, synthetic_campaign
from slipsim.blocks.paper import bench as B
from slipsim.diagrams.batch import SerialExecutor, make_executor

ALL_KINDS = "ramp=1,reversal=1,breakaway=1,vibration=1"
# Table 1's contact, and one with Table 2's viscous scale
SOFT = dict(mu=0.6, beta_a=3e8, sigma0=8.0, sigma_z=0.3, delta=0.0022, gamma=0.2)

# Tolerances, relative to the reference channel's peak over the manoeuvre: worst sample of
# omega, worst sample of the sensed wrench (f_t, tau), worst RMS of any channel. The
# reference is RK4 with h * (fastest plant rate) <= hrate (0.02). Measured over 10 generated
# designs of 24 manoeuvres (Table 1 and a Table-2-like contact), the bench diagram at its
# rtol 1e-6: omega <= 1.1e-4 (vibrations 5.5e-4: a presliding omega of a few 0.01 rad/s
# against the solver's atol) and the wrench <= 9.8e-3 (its inertial part J_c omega_dot is
# the most step-sensitive), RMS <= 4.3e-4; reversals omega 2.4e-2, wrench 5.6e-2, RMS
# 2.1e-3: there the load crosses zero and the CoR (13)-(15) jumps sign, a discontinuous
# right-hand side that both integrators resolve only to their step. The bounds are about
# twice those.
TOL = {"ramp": (3e-4, 2e-2, 1e-3), "breakaway": (3e-4, 2e-2, 1e-3), "vibration": (1e-3, 2e-2, 1e-3),
       "reversal": (5e-2, 1e-1, 5e-3)}


def _design(n, seed, f_n_range=(0.3, 8.0)):
    return design_campaign(n, seed, kinds=ALL_KINDS, twist_fraction=0.3, f_n_range=f_n_range)


def worst_errors(n, seed, hrate, truth=None):
    """Per (kind, channel): the worst sample and the worst RMS error of the batch bench
    against the RK4 reference, relative to the reference channel's peak, over a
    generated design of n manoeuvres (every kind, 30 % pure twists)."""
    d = _design(n, seed)
    ref = synthetic_campaign(design=d, seed=seed, noise=False, truth=truth, bench="rk4", hrate=hrate)
    bat = synthetic_campaign(design=d, seed=seed, noise=False, truth=truth, executor=SerialExecutor())
    np.testing.assert_array_equal(bat.starts, ref.starts)
    names = {v: k for k, v in KINDS.items()}
    worst: dict[tuple[str, str], list[float]] = {}
    for j in range(n):
        s = slice(ref.starts[j], ref.starts[j + 1])
        kind = names[int(d.kind[j])]
        np.testing.assert_array_equal(bat.f_n[s], ref.f_n[s])  # the normal force passes unchanged
        for ch in ("omega", "f_t", "tau"):
            x, y = getattr(bat, ch)[s], getattr(ref, ch)[s]
            scale = np.abs(y).max()
            if scale == 0.0:  # f_t of a pure twist: exactly zero on both
                assert np.all(x == 0.0), (j, kind, ch)
                continue
            e = x - y
            w = worst.setdefault((kind, ch), [0.0, 0.0])
            w[0] = max(w[0], float(np.abs(e).max() / scale))
            w[1] = max(w[1], float(math.sqrt(np.mean(e * e)) / scale))
    return worst


def _compare(n, seed, hrate, truth=None):
    worst = worst_errors(n, seed, hrate, truth)
    bad = {k: v for k, v in worst.items()
           if v[0] > TOL[k[0]][0 if k[1] == "omega" else 1] or v[1] > TOL[k[0]][2]}
    assert not bad, f"beyond tolerance (worst sample, RMS; relative): {bad}"
    return worst


@pytest.mark.parametrize("seed", [int(s) for s in np.random.default_rng(17).integers(0, 2**31, 2)])
def test_batch_bench_matches_rk4_reference(seed):
    worst = _compare(6, seed, hrate=0.02)
    assert len({k for k, _ in worst}) >= 2


@pytest.mark.slow
@pytest.mark.parametrize("truth", [None, SOFT])
@pytest.mark.parametrize("seed", [int(s) for s in np.random.default_rng(18).integers(0, 2**31, 3)])
def test_batch_bench_matches_rk4_reference_more(seed, truth):
    worst = _compare(24, seed, hrate=0.02, truth=truth)
    assert {k for k, _ in worst} == set(KINDS)


def test_bench_load_block_at_hand_computed_instants():
    """Ramp: zero at rest, a_peak f_dir at the ramp's end, the residual after release;
    the torque follows a^(gamma+1); the pre-twist is off before T_REST0 - T_PRE."""
    rng = np.random.default_rng(5)
    for _ in range(20):
        f_dir, tau_dir = rng.normal(0, 1.0), rng.normal(0, 0.01)
        a_peak, t_ramp, gamma = rng.uniform(0.5, 3.0), rng.uniform(0.3, 2.0), rng.uniform(0.05, 0.33)
        blk = B.bench_load(kind=0, f_n=2.0, f_dir=f_dir, tau_dir=tau_dir, a_peak=a_peak, a_break=1.0,
                           t_ramp=t_ramp, gamma=gamma, tau_pre=0.0)
        y = np.zeros(3)
        out = blk.kernel.output
        for t, a in ((0.0, 0.0), (B.T_REST0, 0.0), (B.T_REST0 + t_ramp, a_peak),
                     (B.T_REST0 + 0.5 * t_ramp, 0.5 * a_peak),
                     (B.T_REST0 + t_ramp + B.T_RELEASE + 0.01, B.A_RESIDUAL)):
            out(t, np.zeros(0), np.zeros(0), blk.kernel.p, y)
            assert y[0] == pytest.approx(a * f_dir, rel=1e-12, abs=1e-15)
            assert y[1] == pytest.approx(a ** (gamma + 1.0) * tau_dir, rel=1e-12, abs=1e-15)
            assert y[2] == 2.0
    # reversal: the load reverses, the torque with it (odd power)
    blk = B.bench_load(kind=1, f_dir=1.0, tau_dir=0.01, a_peak=1.0, t_ramp=1.0, gamma=0.25)
    y = np.zeros(3)
    blk.kernel.output(B.T_REST0 + 0.375, np.zeros(0), np.zeros(0), blk.kernel.p, y)  # sin(1.5 pi) = -1
    assert y[0] == pytest.approx(-1.0) and y[1] == pytest.approx(-0.01)
    # pre-twist: none early, full at T_REST0
    blk = B.bench_load(kind=0, f_dir=0.0, tau_dir=0.0, tau_pre=0.002)
    for t, w in ((B.T_REST0 - B.T_PRE - 1e-3, 0.0), (B.T_REST0, 1.0)):
        blk.kernel.output(t, np.zeros(0), np.zeros(0), blk.kernel.p, y)
        assert y[1] == pytest.approx(0.002 * w)


def test_bench_load_and_generator_reject_bad_input():
    with pytest.raises(ValueError, match="kind"):
        B.bench_load(kind=4)
    with pytest.raises(ValueError, match="t_ramp"):
        B.bench_load(t_ramp=0.0)
    with pytest.raises(ValueError, match="'bench'"):
        synthetic_campaign(2, bench="euler")


def test_batch_noise_is_seeded_per_manoeuvre_and_workers_agree():
    """Each manoeuvre draws its own noise (uncorrelated between manoeuvres); the same seed
    repeats; two local worker processes give the very same numbers as this process."""
    a = synthetic_campaign(4, seed=9, executor=SerialExecutor())
    ex = make_executor(workers=2)
    b = synthetic_campaign(4, seed=9, executor=ex, omega_range=(0.05, 0.8))
    np.testing.assert_array_equal(a.f_t, b.f_t)
    np.testing.assert_array_equal(a.tau, b.tau)
    clean = synthetic_campaign(4, seed=9, noise=False, executor=SerialExecutor())
    e = a.f_n - clean.f_n
    n0 = min(a.starts[1], a.starts[2] - a.starts[1])
    e0, e1 = e[:n0], e[a.starts[1]:a.starts[1] + n0]
    assert abs(np.corrcoef(e0, e1)[0, 1]) < 4.0 / math.sqrt(n0)
    assert e.std() == pytest.approx(0.1 / 3, rel=0.1)


def test_bench_diagram_is_the_shipped_one_with_the_truth():
    d = bench_diagram({"mu": 0.5, "gamma": 0.2, "c_tilde_max": 1.5}, noise=False, dt=0.004)
    assert d.effective_params["slider"]["mu"] == 0.5
    assert d.effective_params["bench"]["gamma"] == 0.2
    assert d.effective_params["sensor"]["std_tau"] == 0.0
    assert d.base_step == 0.004
