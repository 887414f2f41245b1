"""Identification (32)-(33): cost through the blocks' kernels, minimum at the truth,
recovery of the well-identified parameters, identifiability, bad input, CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml

from slipsim.analysis.paper.campaign import Campaign, synthetic_campaign
from slipsim.analysis.paper.identification import (
    PARAM_NAMES, PHYSICAL_BOUNDS, TABLE1, ObserverCost, gauss_newton_summary, identify, initial_guess,
    offset_guess, profile_scan,
)


# the paper's ramps at Table 1, unlimited bench (the campaign these checks were made on)
RAMPS = dict(kinds="ramp", twist_fraction=0.0, f_n_range=(0.5, 5.0), sensor_range=False)


@pytest.fixture(scope="module")
def clean():
    return synthetic_campaign(20, seed=5, noise=False, **RAMPS)


@pytest.fixture(scope="module")
def clean_cost(clean):
    return ObserverCost(clean)


@pytest.fixture(scope="module")
def noisy40():
    return synthetic_campaign(40, seed=9, **RAMPS)


def test_replay_is_the_blocks_stepped_one_by_one(clean, clean_cost):
    """The batched cost runs exactly the CoR estimator and observer block kernels."""
    from slipsim.blocks.paper.cor_estimator import cor_estimator
    from slipsim.blocks.paper.observer import observer

    cor = cor_estimator(dt=0.002).kernel
    obs = observer(dt=0.002).kernel
    wh, ct = clean_cost.simulate(TABLE1)
    j = 3
    s = slice(clean.starts[j], clean.starts[j + 1])
    xc, xo = cor.x0.copy(), obs.x0.copy()
    yc, yo, nxc, nxo = np.zeros(3), np.zeros(2), np.zeros(1), np.zeros(2)
    ref = []
    for ft, tq, fn in zip(clean.f_t[s], clean.tau[s], clean.f_n[s]):
        u = np.array([ft, tq, fn])
        cor.output(0.0, xc, u, cor.p, yc)
        uo = np.array([yc[2], fn, yc[0]])  # y (20), f_n, c~
        obs.output(0.0, xo, uo, obs.p, yo)
        ref.append(yo[1])
        obs.step(0.0, xo, uo, obs.p, nxo)
        cor.step(0.0, xc, u, cor.p, nxc)
        xo, xc = nxo.copy(), nxc.copy()
    np.testing.assert_allclose(wh[s], ref, rtol=0, atol=1e-14)
    assert wh[clean.starts[j]] == 0.0  # reset at the start of every manoeuvre


def test_observer_tracks_the_plant_with_the_truth(clean, clean_cost):
    rmse = clean_cost.rmse(TABLE1)
    # floor without noise: the observer's lag 1/(l sigma1) on the fast releases
    assert 0.0 < rmse < 0.03
    assert rmse < 0.05 * np.abs(clean.omega).max()


def test_cost_is_minimal_at_the_truth_on_noiseless_data(clean_cost):
    """Without noise the optimum sits at the truth, up to the bias of the observer's lag
    (finite l): beta_A, delta, gamma are minimal at the truth within +-10 %; mu, weakly
    seen, has its minimum within +-20 % of the truth (about -6 % here)."""
    c0 = clean_cost(TABLE1)
    for k, f_lo, f_hi in (("beta_a", 0.9, 1.1), ("delta", 0.9, 1.1), ("gamma", 0.9, 1.1), ("mu", 0.8, 1.2)):
        for f in (f_lo, f_hi):
            p = dict(TABLE1)
            p[k] *= f
            assert clean_cost(p) > c0, k
    # sigma0 and sigma_z barely matter for this data (the identifiability finding):
    for k in ("sigma0", "sigma_z"):
        for f in (0.9, 1.1):
            p = dict(TABLE1)
            p[k] *= f
            assert abs(clean_cost(p) / c0 - 1.0) < 0.03, k


def test_identify_recovers_well_identified_parameters(noisy40):
    """40 noisy manoeuvres, start 30 % off on every parameter; sigma0, sigma_z held at the
    (wrong) guess as they are not identifiable from such data (see the profile test).

    What such a small campaign determines (tolerances): gamma 2 %; the viscous group
    beta_A delta^4 of sigma1 (17) 5 %. beta_A and delta separately lie on a ridge
    of that group (they are told apart only through the LS normalisation of c~ and
    g), so they are not asserted here; the full 1342-manoeuvre benchmark reports
    them. The fit is at least as good as the truth (noise and the observer's finite
    gain l move the optimum away from it)."""
    truth = noisy40.truth()
    truth = {k: truth[k] for k in PARAM_NAMES}
    cost = ObserverCost(noisy40)
    guess = offset_guess(truth, 0.3)
    res = identify(cost, guess, free=("mu", "beta_a", "delta", "gamma"))
    err = {k: res.params[k] / truth[k] - 1.0 for k in PARAM_NAMES}
    assert abs(err["gamma"]) < 0.02
    assert abs((1 + err["beta_a"]) * (1 + err["delta"]) ** 4 - 1) < 0.05
    assert res.rmse <= cost.rmse(truth) * 1.001
    assert res.rmse < 0.3 * math.sqrt(res.cost_guess)
    assert res.params["sigma0"] == guess["sigma0"]  # fixed ones untouched
    assert res.n_evals == cost.n_evals - 1  # every evaluation counted (one extra: the truth's rmse)
    assert res.history and res.history[-1]["evals"] <= res.n_evals


def test_slsqp_also_descends(clean):
    cost = ObserverCost(clean.subset(range(6)))
    guess = offset_guess(TABLE1, 0.3)
    res = identify(cost, guess, method="SLSQP", free=("beta_a", "delta", "gamma"), maxiter=8)
    assert res.cost < 0.5 * res.cost_guess


def test_profiles_show_which_parameters_are_identifiable(clean_cost):
    scan = profile_scan(clean_cost, TABLE1, span=0.3, points=3)
    rise = scan["rise_at_span"]
    for k in ("beta_a", "delta", "gamma"):
        assert rise[k] > 0.5, k  # cost up by more than 50 % at +-30 %
    for k in ("sigma0", "sigma_z"):
        assert abs(rise[k]) < 0.05, k  # flat: 100 times less
    gn = gauss_newton_summary(clean_cost, TABLE1)
    assert gn["condition_number"] > 1e3  # a nearly flat direction exists
    assert all(math.isfinite(v) for v in gn["relative_std_error"].values())


def test_offset_guess_is_off_on_every_parameter():
    g = offset_guess(TABLE1, 0.3)
    for k in PARAM_NAMES:
        assert abs(g[k] / TABLE1[k] - 1.0) == pytest.approx(0.3)
    assert 0 < g["gamma"] < 1 / 3
    with pytest.raises(ValueError, match="'offset'"):
        offset_guess(TABLE1, 1.5)


def test_initial_guess_from_single_manoeuvres(noisy40):
    ig = initial_guess(noisy40)
    p = ig["params"]
    for k in PARAM_NAMES:
        lo, hi = PHYSICAL_BOUNDS[k]
        assert lo <= p[k] <= hi
    # the sliding slope fixes the viscous group beta_A rho^4 (17) (within the f_n^(4 (gamma - 1/6))
    # of the mid-range gamma guess); the stick phase gives sigma_z
    group = p["beta_a"] * p["delta"] ** 4 / (TABLE1["beta_a"] * TABLE1["delta"] ** 4)
    assert 0.5 < group < 2.0
    assert 0.5 < p["sigma_z"] / TABLE1["sigma_z"] < 2.0
    assert p["gamma"] == pytest.approx(1 / 6)
    assert ig["rotational"] != ig["translational"]
    assert set(ig["notes"]) == set(PARAM_NAMES)


def test_bad_input_is_named():
    c = synthetic_campaign(2, seed=1, noise=False, **RAMPS)
    cost = ObserverCost(c)
    bad = dict(TABLE1, gamma=0.4)
    with pytest.raises(ValueError, match="'gamma'"):
        identify(cost, bad)
    with pytest.raises(ValueError, match="'free'"):
        identify(cost, TABLE1, free=("nu",))
    with pytest.raises(ValueError, match="'method' must be one of least_squares"):
        identify(cost, TABLE1, method="BFGS")
    with pytest.raises(ValueError, match="missing parameter 'mu'"):
        identify(cost, {k: v for k, v in TABLE1.items() if k != "mu"})
    # a jittery clock: the observer runs at a fixed rate
    t = c.t.copy()
    t[5] += 0.0005
    jit = Campaign(t=t, manoeuvre=c.manoeuvre, f_n=c.f_n, f_t=c.f_t, tau=c.tau, omega=c.omega, starts=c.starts)
    with pytest.raises(ValueError, match="sample period varies"):
        ObserverCost(jit)


def test_cli_identify_writes_yaml_json_and_figures(tmp_path):
    from slipsim.cli import main
    from slipsim.blocks.paper.observer import observer

    data = tmp_path / "c.csv"
    assert main(["campaign", "-o", str(data), "--manoeuvres", "8", "--seed", "3"]) == 0
    out = tmp_path / "id"
    assert main(["identify", str(data), "-o", str(out), "--guess-offset", "0.3", "--maxiter", "15",
                 "--fix", "sigma0", "--fix", "sigma_z"]) == 0
    params = yaml.safe_load((out / "params.yaml").read_text())
    assert set(params) == set(PARAM_NAMES)
    observer(**params)  # usable as block parameters
    rep = json.loads((out / "identification.json").read_text())
    assert rep["n_manoeuvres"] == 8 and rep["cost_evaluations"] > 0
    assert rep["criterion"] == "friction" and rep["loss"] == "huber" and rep["prefilter_hz"] == 20  # the defaults
    assert rep["criterion_rmse"] <= rep["criterion_rmse_guess"]
    assert set(rep["relative_error"]) == set(PARAM_NAMES)
    assert math.isfinite(rep["rmse"]) and math.isfinite(rep["rmse_truth"])  # (32) of the observer, reported
    for f in ("figure5.png", "profiles.png"):
        assert (out / f).stat().st_size > 10_000
    # no truth in the file: --guess-offset is refused with a one-line error
    lines = [ln for ln in data.read_text().splitlines() if not ln.startswith("# truth.")]
    (tmp_path / "nt.csv").write_text("\n".join(lines) + "\n")
    assert main(["identify", str(tmp_path / "nt.csv"), "-o", str(out), "--guess-offset", "0.3"]) == 2
    assert main(["identify", str(data), "-o", str(out), "--fix", "nu"]) == 2


# ---------------------------------------------------------------------------
# The solver: bounded least squares, converged by the gradient; conventions of real data
# ---------------------------------------------------------------------------


def test_least_squares_states_convergence_and_beats_the_sqp(clean):
    """least_squares stops on the gradient or the cost change (not on the step alone),
    states the gradient norm, and reaches at least the cost trust-constr reaches."""
    cost = ObserverCost(clean.subset(range(8)))
    guess = offset_guess(TABLE1, 0.2)
    free = ("beta_a", "delta", "gamma")
    res = identify(cost, guess, free=free, maxiter=30)
    assert res.success and "(converged" in res.message, res.message
    assert res.status == 1 or res.grad_norm < 1e-3 or res.newton_step < 1e-3
    assert "gradient" in res.message and math.isfinite(res.grad_norm)
    assert res.history and all(math.isfinite(h["grad_norm"]) for h in res.history)
    sqp = identify(cost, guess, free=free, method="trust-constr", maxiter=30)
    assert res.cost <= sqp.cost * 1.01
    assert res.cost < 0.2 * res.cost_guess
    # bounds hold
    for k in free:
        lo, hi = res.bounds[k]
        assert lo <= res.params[k] <= hi


def test_profiles_through_the_optimum_report_a_lower_point(clean_cost):
    """Off the optimum, a profile point below the centre is returned for a restart."""
    off = dict(TABLE1, gamma=TABLE1["gamma"] * 0.8)
    scan = profile_scan(clean_cost, off, points=5, names=("gamma",))
    assert scan["lower"] is not None and scan["lower"]["name"] == "gamma"
    assert scan["lower"]["value"] > off["gamma"]
    at = profile_scan(clean_cost, TABLE1, points=3, names=("gamma",))
    assert at["lower"] is None


@pytest.mark.parametrize("flip", [False, True])
def test_reversed_omega_is_warned(clean, flip):
    from slipsim.analysis.paper.identification import check_conventions

    c = clean.subset(range(6))
    if flip:
        c = Campaign(t=c.t, manoeuvre=c.manoeuvre, f_n=c.f_n, f_t=c.f_t, tau=c.tau, omega=-c.omega,
                     starts=c.starts, source="flipped.csv")
    warn = check_conventions(ObserverCost(c), TABLE1)
    assert bool([w for w in warn if "reversed" in w]) == flip
    assert not [w for w in warn if "at rest" in w]


def test_manoeuvre_not_at_rest_is_warned(clean):
    from slipsim.analysis.paper.identification import check_conventions

    c = clean.subset(range(4))
    # drop the first 0.4 s of manoeuvre 1: it now starts mid-slide
    j = 1
    k0 = c.starts[j] + int(np.argmax(np.abs(c.omega[c.starts[j]:c.starts[j + 1]])))
    keep = np.ones(c.n_samples, dtype=bool)
    keep[c.starts[j]:k0] = False
    sub = Campaign(t=c.t[keep], manoeuvre=c.manoeuvre[keep], f_n=c.f_n[keep], f_t=c.f_t[keep], tau=c.tau[keep],
                   omega=c.omega[keep], starts=np.concatenate([[0], np.flatnonzero(np.diff(c.manoeuvre[keep])) + 1,
                                                               [keep.sum()]]).astype(np.int64))
    warn = check_conventions(ObserverCost(sub), TABLE1)
    assert any("do not start at rest" in w and "index 1" in w for w in warn)


def test_cli_warns_on_reversed_omega_and_takes_fit_options(tmp_path, capsys):
    from slipsim.analysis.paper.campaign_io import load_campaign, save_campaign
    from slipsim.cli import main

    data = tmp_path / "c.csv"
    assert main(["campaign", "-o", str(data), "--manoeuvres", "4", "--seed", "5", "--kinds", "ramp"]) == 0
    c = load_campaign(data)
    flipped = Campaign(t=c.t, manoeuvre=c.manoeuvre, f_n=c.f_n, f_t=c.f_t, tau=c.tau, omega=-c.omega,
                       starts=c.starts, meta=c.meta)
    save_campaign(flipped, tmp_path / "flipped.csv")
    out = tmp_path / "id"
    capsys.readouterr()
    assert main(["identify", str(tmp_path / "flipped.csv"), "-o", str(out), "--guess-offset", "0.2",
                 "--maxiter", "2", "--no-scan", "--l", "5000", "--prefilter", "25"]) == 0
    text = capsys.readouterr().out
    assert "WARNING" in text and "omega looks reversed" in text
    rep = json.loads((out / "identification.json").read_text())
    assert rep["observer"]["l"] == 5000 and rep["observer"]["relax_rate"] == 5000 and rep["prefilter_hz"] == 25
    assert rep["warnings"]
    assert main(["identify", str(data), "-o", str(out), "--prefilter", "300"]) == 2  # above Nyquist: one line


# ---------------------------------------------------------------------------
# The friction criterion (analysis/paper/friction_cost.py): forward LuGre torque from the measured ω
# ---------------------------------------------------------------------------


def _random_truth(rng):
    """A contact away from Table 1 (β_A between Table 2's and Table 1's, 0 < γ < 1/3)."""
    return {"mu": float(rng.uniform(0.3, 1.1)), "beta_a": float(10 ** rng.uniform(8.0, 9.0)),
            "sigma0": float(10 ** rng.uniform(0.6, 1.4)), "sigma_z": float(10 ** rng.uniform(-1.7, -0.7)),
            "delta": float(rng.uniform(1.5e-3, 3e-3)), "gamma": float(rng.uniform(0.1, 0.3))}


@pytest.fixture(scope="module", params=[11, pytest.param(12, marks=pytest.mark.slow)])
def hidden(request):
    """(truth, noisy campaign) of a seeded random truth, the default manoeuvre mix within the sensor range."""
    truth = _random_truth(np.random.default_rng(request.param))
    return truth, synthetic_campaign(60, seed=request.param, truth=truth, f_n_range=(1.0, 8.0))


def test_exact_bristle_step_matches_scipy():
    """The model's z step (exact for ω held over a sample, then R3) against scipy's Radau on (1) + R3."""
    from scipy.integrate import solve_ivp

    from slipsim.analysis.paper.friction_cost import _advance_z
    from slipsim.blocks.paper.contact import nb_bristle_relax

    rng = np.random.default_rng(4)
    for _ in range(20):
        s0, g, h = 10 ** rng.uniform(0, 2), 10 ** rng.uniform(-4, -2), 0.002
        w = float(rng.choice([-1, 1]) * 10 ** rng.uniform(-4, 0))
        z0 = float(rng.uniform(-1, 1) * g / s0)
        ref = solve_ivp(lambda t, z: [w - s0 * z[0] * abs(w) / g], (0, h), [z0], method="Radau", rtol=1e-11,
                        atol=1e-15).y[0, -1]
        assert _advance_z(z0, w, g, s0, h, 1000.0) == pytest.approx(ref, rel=1e-6, abs=1e-12 * g / s0)
    # beyond the bound at rest: relaxes at r exactly (ω = 0: (1) is the relaxation alone)
    zmax, r = 1e-4, 1000.0
    ref = solve_ivp(lambda t, z: [nb_bristle_relax(z[0], zmax, r)], (0, 0.002), [3 * zmax], rtol=1e-11, atol=1e-16)
    assert _advance_z(3 * zmax, 0.0, zmax, 1.0, 0.002, r) == pytest.approx(ref.y[0, -1], rel=1e-6)


def test_friction_model_reproduces_the_plant_torque(hidden):
    """At the truth, noiseless, unfiltered, the model's torque is the plant's friction about the CoR within
    a small fraction of the signal (what is left: the CoR estimator's c~ against the plant's, the sample hold)."""
    from slipsim.analysis.paper.friction_cost import FrictionCost

    truth, _ = hidden
    clean = synthetic_campaign(20, seed=3, truth=truth, noise=False, f_n_range=(1.0, 8.0))
    cost = FrictionCost(clean, prefilter_hz=0.0, loss="linear")
    yhat, y = cost.torque(truth)
    r = yhat - y
    assert np.median(np.abs(r)) < 0.02 * np.sqrt(np.mean(y**2))
    # ω reversed: the model torque reverses with it, so the criterion rises by orders of magnitude
    rev = Campaign(t=clean.t, manoeuvre=clean.manoeuvre, f_n=clean.f_n, f_t=clean.f_t, tau=clean.tau,
                   omega=-clean.omega, starts=clean.starts)
    assert FrictionCost(rev, prefilter_hz=0.0, loss="linear")(truth) > 30 * cost(truth)


def test_friction_criterion_recovers_the_truth_with_noise(hidden):
    """Sensor noise on, 20 Hz low-pass, Huber: μ, β_A, δ, γ within 5 % from 30 % off, and the fit
    converged by its gradient; σ0 is no longer flat (its profile rises by more than 10 % at ±30 %)."""
    from slipsim.analysis.paper.friction_cost import FrictionCost

    truth, noisy = hidden
    cost = FrictionCost(noisy)
    assert cost.loss == "huber" and 0 < cost.f_scale < 3e-3  # 3 noise deviations of y, N*m
    res = identify(cost, offset_guess(truth, 0.3), maxiter=40)
    err = {k: res.params[k] / truth[k] - 1.0 for k in PARAM_NAMES}
    assert all(abs(err[k]) < 0.05 for k in ("mu", "beta_a", "delta", "gamma")), err
    assert res.cost <= cost(truth) * 1.001
    scan = profile_scan(cost, res.params, points=3, names=("sigma0", "mu"))
    assert scan["rise_at_span"]["sigma0"] > 0.1 and scan["rise_at_span"]["mu"] > 1.0


def test_identify_in_stages_matches_one_stage():
    """A subset fit and a polish on all reach the one-stage optimum (same cost within 0.5 %)."""
    from slipsim.analysis.paper.friction_cost import FrictionCost
    from slipsim.analysis.paper.identification import identify_in_stages

    truth = _random_truth(np.random.default_rng(21))
    c = synthetic_campaign(24, seed=21, truth=truth, f_n_range=(1.0, 8.0))
    cost = FrictionCost(c)
    guess = offset_guess(truth, 0.2)
    one = identify(cost, guess, maxiter=30)
    two = identify_in_stages(cost, guess, stage_manoeuvres=10, maxiter=30)
    assert [s["manoeuvres"] for s in two.stages] == [10, 24]
    assert two.cost <= one.cost * 1.005
    assert two.n_evals == sum(s["evals"] for s in two.stages)
    with pytest.raises(ValueError, match="stage_manoeuvres"):
        identify_in_stages(cost, guess, stage_manoeuvres=3)
    with pytest.raises(ValueError, match="polish_iterations"):
        identify_in_stages(cost, guess, polish_iterations=0)


def test_friction_cost_bad_input_is_one_line(clean):
    from slipsim.analysis.paper.friction_cost import FrictionCost

    for kw, word in (({"prefilter_hz": -1.0}, "prefilter_hz"), ({"loss": "cauchy"}, "loss"),
                     ({"model_relax_rate": float("nan")}, "model_relax_rate"), ({"prefilter_hz": 400.0}, "Nyquist")):
        with pytest.raises(ValueError, match=word) as e:
            FrictionCost(clean, **kw)
        assert "\n" not in str(e.value)


def test_unit_spellings_are_one_table(tmp_path):
    """Recorded logs and campaign CSVs read units through blocks.units.SPELLINGS alike."""
    from slipsim.analysis.paper.campaign_io import load_campaign
    from slipsim.blocks.library.recordings import RecordingError, to_si
    from slipsim.blocks.units import SPELLINGS, spelling_to_si

    for u, (f, si) in SPELLINGS.items():
        assert to_si(u, where="x") == (f, si)
        assert spelling_to_si(u.lower(), ignore_case=True) == (f, si)
    assert to_si("N mm", where="x") == (1e-3, "N*m") and to_si("N·mm", where="x") == (1e-3, "N*m")
    with pytest.raises(RecordingError, match="unknown unit"):
        to_si("furlong", where="x")
    rows = ["t [ms],manoeuvre,f_n [mN],f_t [N],tau [N mm],omega [deg/s]"] + [
        f"{2 * k},0,{1000 + k},0.1,{k},{k}" for k in range(5)]
    (tmp_path / "u.csv").write_text("\n".join(rows) + "\n")
    c = load_campaign(tmp_path / "u.csv")
    assert c.t[1] == pytest.approx(2e-3) and c.f_n[0] == pytest.approx(1.0) and c.tau[2] == pytest.approx(2e-3)
    assert c.omega[3] == pytest.approx(3 * math.pi / 180)
    (tmp_path / "b.csv").write_text(rows[0].replace("[N mm]", "[N*s]") + "\n" + "\n".join(rows[1:]) + "\n")
    with pytest.raises(ValueError, match=r"expected \[N\*m\] \(accepted: N\*m, Nm, N.m, N\*mm"):
        load_campaign(tmp_path / "b.csv")


def test_refine_guess_moves_a_decades_off_sigma_z_back(hidden):
    """σ_z guessed 100× too large (as one stick phase can give) comes back inside the fit's default bounds
    (a factor 10 around the guess), σ0 guessed at 0.3× within a factor 2; the cost falls."""
    from slipsim.analysis.paper.friction_cost import FrictionCost
    from slipsim.analysis.paper.identification import refine_guess

    truth, noisy = hidden
    cost = FrictionCost(noisy)
    bad = dict(truth, sigma_z=truth["sigma_z"] * 100.0, sigma0=truth["sigma0"] * 0.3)
    out = refine_guess(cost, bad)
    assert 1 / 9 < out["params"]["sigma_z"] / truth["sigma_z"] < 9
    assert 1 / 2 < out["params"]["sigma0"] / truth["sigma0"] < 2
    assert cost(out["params"]) < cost(bad)
    assert set(out["notes"]) == {"sigma_z", "sigma0"}
    with pytest.raises(ValueError, match="decades"):
        refine_guess(cost, truth, decades=(0, 1))
