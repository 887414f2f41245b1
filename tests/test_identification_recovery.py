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


def _truth_far(rng):
    """A contact the single-manoeuvre rule guessed badly (truth B of the recovery table and around it:
    γ near 1/3, Table-2-like β_A): γ 0.25..0.32, β_A 1.5e7..6e7."""
    return {"mu": float(rng.uniform(0.5, 1.0)), "beta_a": float(10 ** rng.uniform(7.2, 7.8)),
            "sigma0": float(10 ** rng.uniform(1.0, 1.5)), "sigma_z": float(10 ** rng.uniform(-1.5, -1.0)),
            "delta": float(rng.uniform(1.3e-3, 2.5e-3)), "gamma": float(rng.uniform(0.25, 0.32))}


@pytest.mark.parametrize("seed, noise, n", [(51, False, 60), pytest.param(52, True, 240, marks=pytest.mark.slow),
                                            pytest.param(53, False, 60, marks=pytest.mark.slow),
                                            pytest.param(54, True, 240, marks=pytest.mark.slow)])
def test_initial_guess_reads_gamma_and_mu_delta_off_the_twists(seed, noise, n):
    """γ and μ δ from the twists' dry torque across f_n (4), (18), μ from the near-translations: on a
    noiseless campaign γ within 0.01 and μ δ within 2 %; with noise (more manoeuvres: γ's s.e. is ~0.06
    on 25 noisy twists, and the noise biases it by up to ~0.1: README) γ within 0.1 and μ δ within 25 %.
    Before (γ = 1/6, δ from two slopes), noiseless truth B started the fit at δ 2.6x, β_A 10x off."""
    from slipsim.analysis.paper.initial_guess import _dry_levels

    truth = _truth_far(np.random.default_rng(seed))
    c = synthetic_campaign(n, seed=seed, truth=truth, noise=noise, twist_fraction=0.4, f_n_range=(1.0, 8.0))
    dry = _dry_levels(c, 1.5)
    assert dry is not None and dry["twists"] >= 10
    tol_g, tol_md, tol_mu = (0.1, 0.25, 0.1) if noise else (0.01, 0.02, 0.05)
    assert abs(dry["gamma"] - truth["gamma"]) < tol_g, (truth, dry)
    assert abs(dry["mu_delta"] / (truth["mu"] * truth["delta"]) - 1.0) < tol_md, (truth, dry)
    assert abs(dry["mu"] / truth["mu"] - 1.0) < tol_mu, (truth, dry)
    p = initial_guess(c)["params"]
    assert abs(p["delta"] / truth["delta"] - 1.0) < tol_md + tol_mu
    if not noise:  # one rotational slope: with noise it can be decades off (the multi-start's grid is there for it)
        assert 1 / 2 < p["beta_a"] / truth["beta_a"] < 2


def test_initial_guess_without_twists_falls_back_to_the_pair_rule():
    """No twists (twist_fraction 0, ramps only): γ = 1/6 and δ from the two slopes, as before."""
    c = synthetic_campaign(12, seed=3, noise=False, kinds="ramp", twist_fraction=0.0, f_n_range=(1.0, 8.0))
    ig = initial_guess(c)
    assert ig["twists"] is None or ig["twists"]["twists"] >= 10
    if ig["twists"] is None:
        assert ig["params"]["gamma"] == pytest.approx(1 / 6)
        assert "slopes" in ig["notes"]["delta"]


@pytest.mark.slow
def test_noiseless_truth_b_recovers_from_the_data_own_guess():
    """The defect of round 5: noiseless truth B (μ 0.8, β_A 2e7, σ0 30, σ_z 0.1, δ 1.5e-3, γ 0.3) fitted from
    the data's own guess ended at μ +49 %, β_A and γ at their bounds (the old rule on this campaign: β_A
    −95 %, δ −6 %, γ +10 %). Now, with σ_z from the twists as the CLI does: within 2 % on 300 manoeuvres,
    β_A (weakly seen with this small viscous term: < 1 % cost at ±30 % on 1342) within 5 %."""
    truth = {"mu": 0.8, "beta_a": 2e7, "sigma0": 30.0, "sigma_z": 0.1, "delta": 1.5e-3, "gamma": 0.3}
    c = synthetic_campaign(300, seed=0, truth=truth, noise=False)
    cost = FrictionCost(c)
    g = initial_guess(c, c_tilde_max=cost.c_tilde_max)["params"]
    sub = cost.on(c.subset(np.unique(np.linspace(0, c.n_manoeuvres - 1, 60).round().astype(np.int64))))
    g = multistart_guess(sub, refine_guess(sub, g)["params"], manoeuvres=60)["params"]
    res = identify_in_stages(cost, g, stage_manoeuvres=150, maxiter=40)
    from slipsim.analysis.paper.identification import refit_sigma_z_on_twists

    p = dict(res.params, sigma_z=refit_sigma_z_on_twists(cost, res.params, jointly=("delta", "sigma0"))["sigma_z"])
    err = {k: p[k] / truth[k] - 1.0 for k in PARAM_NAMES}
    assert all(abs(err[k]) < (0.05 if k == "beta_a" else 0.02) for k in PARAM_NAMES), str(err)


@pytest.fixture(scope="module", params=[61, pytest.param(62, marks=pytest.mark.slow), pytest.param(63, marks=pytest.mark.slow)])
def twisty(request):
    """Noise on, half of 100 manoeuvres pure twists (~55), a truth from _truth_far."""
    truth = _truth_far(np.random.default_rng(request.param))
    return truth, synthetic_campaign(100, seed=request.param, truth=truth, twist_fraction=0.5, f_n_range=(1.0, 8.0))


def test_twist_refit_of_sigma_z_jointly_with_what_g_depends_on(twisty):
    """σ_z on the pure twists (~55, noise on): from the truth with σ_z 100x low the grid start brings it back
    within 8 %; with δ 3 % low (the others at the truth) σ_z alone follows g's error (a gain of 3-17 here:
    off by > 8 %), refitted jointly with (δ, σ0), what g and the bristle rate σ0|ω|z/g depend on there, δ
    comes back within 1 % and σ_z within 6 %, closer than alone."""
    from slipsim.analysis.paper.identification import refit_sigma_z_on_twists

    truth, c = twisty
    cost = FrictionCost(c)
    r = refit_sigma_z_on_twists(cost, dict(truth, sigma_z=truth["sigma_z"] / 100.0))
    assert r is not None and r["manoeuvres"] >= 10
    assert abs(r["sigma_z"] / truth["sigma_z"] - 1.0) < 0.08, r
    off = dict(truth, delta=truth["delta"] * 0.97)
    alone = refit_sigma_z_on_twists(cost, off)
    joint = refit_sigma_z_on_twists(cost, off, jointly=("delta", "sigma0"))
    assert set(joint["jointly"]) == {"delta", "sigma0"}
    assert abs(joint["jointly"]["delta"] / truth["delta"] - 1.0) < 0.01, joint
    e_alone, e_joint = (abs(x["sigma_z"] / truth["sigma_z"] - 1.0) for x in (alone, joint))
    assert e_alone > 0.08 and e_joint < 0.06 and e_joint < 0.5 * e_alone, (alone, joint)
    for bad in (("sigma_z",), ("zeta",)):
        with pytest.raises(ValueError, match="jointly") as e:
            refit_sigma_z_on_twists(cost, truth, jointly=bad)
        assert "\n" not in str(e.value)


def test_cli_twist_jointly_is_checked_before_work(tmp_path, capsys):
    from slipsim.cli import main

    data = tmp_path / "c.csv"
    data.write_text("t,manoeuvre,f_n,f_t,tau,omega\n0,0,1,0,0,0\n0.002,0,1,0,0,0\n", encoding="utf-8")
    assert main(["identify", str(data), "-o", str(tmp_path / "id"), "--twist-jointly", "delta,zeta"]) == 2
    err = capsys.readouterr().err
    assert "--twist-jointly" in err and "zeta" in err and err.count("\n") == 1
    assert not (tmp_path / "id").exists()


def test_weigh_manoeuvres_scales_by_the_inverse_residual_spread(hidden):
    """A manoeuvre whose residual RMS is k times the median gets 1/k (clipped to 1/10..10); weighted residual
    RMS per manoeuvre then equal (the unclipped ones); sample_scale None restores the plain residual."""
    truth, noisy = hidden
    cost = FrictionCost(noisy)
    p = dict(truth, delta=truth["delta"] * 1.05)
    plain = cost.residual(p)
    fac = cost.weigh_manoeuvres(p, clip=10.0)
    assert fac.shape == (noisy.n_manoeuvres,) and np.all((fac >= 0.1) & (fac <= 10.0))
    rw = cost.residual(p)
    rms = np.sqrt(np.add.reduceat(rw * rw, noisy.starts[:-1]) / np.diff(noisy.starts))
    free = (fac > 0.1) & (fac < 10.0)
    assert np.allclose(rms[free], np.median(np.sqrt(np.add.reduceat(plain * plain, noisy.starts[:-1]) / np.diff(noisy.starts))))
    cost.sample_scale = None
    assert np.array_equal(cost.residual(p), plain)


def test_twists_read_delta_and_gamma_where_the_cor_noise_does_not_reach_g(twisty):
    """δ 5 % low and γ 0.03 low (the others at the truth): refitted on the twists jointly with σ0 and σ_z
    (what slipsim identify does before its last polish) δ comes back within 1.5 % and γ within 0.015."""
    from slipsim.analysis.paper.identification import refit_sigma_z_on_twists

    truth, c = twisty
    off = dict(truth, delta=truth["delta"] * 0.95, gamma=truth["gamma"] - 0.03)
    r = refit_sigma_z_on_twists(FrictionCost(c), off, jointly=("delta", "gamma", "sigma0"))
    assert abs(r["jointly"]["delta"] / truth["delta"] - 1.0) < 0.015, r["jointly"]
    assert abs(r["jointly"]["gamma"] - truth["gamma"]) < 0.015, r["jointly"]
