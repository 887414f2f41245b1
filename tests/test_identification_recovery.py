"""Issue #12, round 4: the friction criterion's bristle integration and inertial correction,
the multi-start initial guess, and recovery from the data's own guess (slow)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from slipsim.analysis.paper.campaign import synthetic_campaign
from slipsim.analysis.paper.friction_cost import FrictionCost, _advance_z, _omega_between
from slipsim.analysis.paper.identification import PARAM_NAMES, identify, identify_in_stages
from slipsim.analysis.paper.initial_guess import initial_guess, multistart_guess, refine_guess


def _truth(rng):
    """A contact away from Table 1: β_A from Table-2-like 2e7 to 1e9, 0 < γ < 1/3."""
    return {"mu": float(rng.uniform(0.3, 1.1)), "beta_a": float(10 ** rng.uniform(7.3, 9.0)),
            "sigma0": float(10 ** rng.uniform(0.6, 1.5)), "sigma_z": float(10 ** rng.uniform(-1.7, -0.7)),
            "delta": float(rng.uniform(1.5e-3, 3e-3)), "gamma": float(rng.uniform(0.1, 0.3))}


def test_bristle_step_beyond_the_bound_matches_scipy():
    """_advance_z from beyond the bristle bound, ω of both signs: (1) + R3 by Radau (exact: the
    relaxation until z is back on the bound, then (1) inside it)."""
    from scipy.integrate import solve_ivp

    from slipsim.blocks.paper.contact import nb_bristle_rate

    rng = np.random.default_rng(7)
    for _ in range(30):
        s0, g, r = 10 ** rng.uniform(0, 2), 10 ** rng.uniform(-4, -2), 10 ** rng.uniform(2, 3.5)
        h = 10 ** rng.uniform(-5, -3)
        zmax = g / s0
        z0 = float(rng.choice([-1, 1]) * zmax * rng.uniform(1.01, 3.0))
        w = float(rng.choice([-1, 1]) * 10 ** rng.uniform(-4, 0))
        ref = solve_ivp(lambda t, z: [nb_bristle_rate(z[0], w, g, s0, r)], (0, h), [z0], method="Radau",
                        rtol=1e-11, atol=1e-16 * zmax).y[0, -1]
        got = _advance_z(z0, w, g, s0, h, r)
        assert abs(got) <= abs(z0) * (1 + 1e-12)
        assert got == pytest.approx(ref, rel=1e-5, abs=1e-7 * zmax)


def test_omega_between_samples_is_exact_on_linear_and_hits_the_samples():
    rng = np.random.default_rng(2)
    w = rng.normal(size=12)
    for k in range(0, 11):
        assert _omega_between(w, k, 0, 12, 0.0) == pytest.approx(w[k])
        assert _omega_between(w, k, 0, 12, 1.0) == pytest.approx(w[k + 1])
    a, b = rng.normal(size=2)
    lin = a + b * np.arange(12.0)
    for s in rng.uniform(size=5):
        assert _omega_between(lin, 4, 0, 12, float(s)) == pytest.approx(a + b * (4 + s))


@pytest.fixture(scope="module", params=[31, pytest.param(32, marks=pytest.mark.slow)])
def hidden(request):
    rng = np.random.default_rng(request.param)
    truth = _truth(rng)
    return truth, synthetic_campaign(40, seed=request.param, truth=truth, f_n_range=(1.0, 8.0))


def test_inertial_correction_brings_the_model_onto_the_plant(hidden):
    """Noiseless, unfiltered, at the truth: adding the slider's inertial wrench back (J of the file)
    lowers the criterion's RMSE (the CoR estimator then reads the load's CoR, as the plant uses)."""
    truth, _ = hidden
    clean = synthetic_campaign(16, seed=4, truth=truth, noise=False, f_n_range=(1.0, 8.0))
    assert clean.meta["J"] > 0
    with_j = FrictionCost(clean, prefilter_hz=0.0, loss="linear")
    without = FrictionCost(clean, prefilter_hz=0.0, loss="linear", inertia=0.0)
    assert with_j.inertia == clean.meta["J"]
    assert with_j.rmse(truth) < 0.95 * without.rmse(truth)
    # substeps with omega interpolated: never worse than one step per sample
    one = FrictionCost(clean, prefilter_hz=0.0, loss="linear", model_substeps=1)
    assert with_j.rmse(truth) <= one.rmse(truth) * 1.02


def test_multistart_brings_a_far_guess_back(hidden):
    """β_A 8x and σ_z 20x off (outside a fit's factor-10 bounds for σ_z): the multi-start on a subset
    ends within 15 % on μ, β_A, σ0, δ, γ, and at a lower cost than the start."""
    truth, noisy = hidden
    cost = FrictionCost(noisy)
    bad = dict(truth, beta_a=truth["beta_a"] * 8.0, sigma_z=truth["sigma_z"] * 20.0)
    out = multistart_guess(cost, bad, manoeuvres=16, polish=2, maxiter=8)
    err = {k: out["params"][k] / truth[k] - 1.0 for k in PARAM_NAMES}
    assert all(abs(err[k]) < 0.15 for k in ("mu", "beta_a", "sigma0", "delta", "gamma")), err
    assert len(out["starts"]) == 2 and min(s["cost"] for s in out["starts"]) < min(s["start_cost"] for s in out["starts"])
    assert set(out["notes"]) == set(PARAM_NAMES)


def test_guess_functions_reject_bad_input_in_one_line(hidden):
    truth, noisy = hidden
    cost = FrictionCost(noisy)
    for kw, word in (({"manoeuvres": 1}, "manoeuvres"), ({"polish": 0}, "polish"), ({"manoeuvres": True}, "manoeuvres")):
        with pytest.raises(ValueError, match=word) as e:
            multistart_guess(cost, truth, **kw)
        assert "\n" not in str(e.value)
    for kw, word in (({"inertia": -1.0}, "inertia"), ({"inertia": float("nan")}, "inertia"),
                     ({"model_substeps": 0}, "model_substeps"), ({"model_substeps": 2.5}, "model_substeps")):
        with pytest.raises(ValueError, match=word) as e:
            FrictionCost(noisy, **kw)
        assert "\n" not in str(e.value)
    with pytest.raises(ValueError, match="missing parameter"):
        multistart_guess(cost, {"mu": 0.5})


def test_cli_identify_with_multistart_writes_strict_json(tmp_path):
    """The data's own guess with the multi-start, --inertia given; identification.json is strict JSON."""
    from slipsim.cli import main

    data = tmp_path / "c.csv"
    assert main(["campaign", "-o", str(data), "--manoeuvres", "6", "--seed", "6"]) == 0
    out = tmp_path / "id"
    assert main(["identify", str(data), "-o", str(out), "--multistart", "6", "--maxiter", "3", "--no-scan",
                 "--stage-manoeuvres", "0", "--inertia", "7.4e-4"]) == 0

    def no_constants(s):
        raise AssertionError(f"non-JSON token {s}")

    rep = json.loads((out / "identification.json").read_text(), parse_constant=no_constants)
    assert rep["inertia"] == pytest.approx(7.4e-4)
    assert len(rep["guess_rule"]["multistart"]["starts"]) == 2
    assert main(["identify", str(data), "-o", str(out), "--inertia", "-1"]) == 2


@pytest.mark.slow
@pytest.mark.parametrize("seed", [41, 42])
def test_recovery_from_the_data_own_guess(seed):
    """400 manoeuvres, noise on, nothing of the truth used: the single-manoeuvre guess, the
    (σ0, σ_z) grid, the multi-start, two stages; μ, β_A, σ0, δ, γ within 5 % (σ_z: see the README)."""
    truth = _truth(np.random.default_rng(seed))
    c = synthetic_campaign(400, seed=seed, truth=truth, f_n_range=(1.0, 8.0))
    cost = FrictionCost(c)
    g = initial_guess(c, c_tilde_max=cost.c_tilde_max)["params"]
    sub = cost.on(c.subset(np.unique(np.linspace(0, c.n_manoeuvres - 1, 60).round().astype(np.int64))))
    g = multistart_guess(sub, refine_guess(sub, g)["params"], manoeuvres=60)["params"]
    res = identify_in_stages(cost, g, stage_manoeuvres=150, maxiter=40)
    err = {k: res.params[k] / truth[k] - 1.0 for k in PARAM_NAMES}
    assert all(abs(err[k]) < 0.05 for k in ("mu", "beta_a", "sigma0", "delta", "gamma")), (truth, err)
    assert math.isfinite(res.grad_norm)
