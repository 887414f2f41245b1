"""distributed_slider: the grid's limit surface, Coulomb limits, hand-calculated steady
states, symmetries, dissipation, agreement with the reduced slider and with an
independent stiff integrator (scipy LSODA) of the same continuous equations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slipsim.blocks.paper import contact as C
from slipsim.blocks.paper.distributed_contact import (
    cell_coefficients,
    contact_grid,
    ls_grid,
    nb_dissipation,
    nb_rhs,
    steady_wrench,
)
from slipsim.blocks.paper.distributed_slider import N_FIXED_STATES, distributed_slider, grid_of
from slipsim.blocks.paper.slider import slider, slider_terms

OUT = {n: i for i, n in enumerate(("f_t", "tau", "omega", "z", "c_tilde", "y", "theta", "slip", "f_x", "v_x",
                                   "v_y", "c_tilde_y", "slide", "power", "energy", "rho"))}


def _run(block, u, steps):
    """Step the block's kernels with a constant (or callable) input; outputs per step."""
    k = block.kernel
    x = k.x0.copy()
    xn = np.empty_like(x)
    y = np.empty(k.noutputs)
    rows = []
    for i in range(steps):
        ui = np.asarray(u(i * k.dt) if callable(u) else u, dtype=float)
        k.step(i * k.dt, x, ui, k.p, xn)
        x, xn = xn, x
        k.output((i + 1) * k.dt, x, ui, k.p, y)
        rows.append(y.copy())
    return np.array(rows), x


def _grid_tau_max(block, cp, f_n):
    """Coulomb torque of a pure rotation on the block's grid: μ f_n ρ Σ q r~ (N·m)."""
    g = grid_of(block)
    rho = cp.delta * f_n**cp.gamma
    return cp.mu * f_n * rho * float(np.sum(g[:, 3] * np.hypot(g[:, 0], g[:, 1])))


# ---------------------------------------------------------------------------
# quasi-static: the grid's limit surface against blocks.paper.contact
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("shape, tol", [("square", 4e-3), ("polar", 1.5e-3)])
def test_limit_surface_converges_to_the_reduced_models(shape, tol):
    rng = np.random.default_rng(3)
    c = np.concatenate([[0.0], 10 ** rng.uniform(-2, 1.5, 40)]) * rng.choice([-1, 1], 41)
    cp = C.ContactParams()
    f_ref, t_ref = C.ls_functions(c, zeta=cp.zeta)
    errs = []
    for n in (11, 21, 41):
        f, t = ls_grid(contact_grid(n, shape, cp.k), c, cp.zeta)
        errs.append(max(np.abs(f - f_ref).max(), np.abs(t - t_ref).max()))
    assert errs[1] < tol
    assert errs[2] < errs[1] < errs[0]  # converges with the grid


def test_limit_surface_limits_and_signs():
    g = contact_grid(21, "polar", C.ContactParams().k)
    w0 = steady_wrench(g, 0.0)
    assert abs(w0[1]) < 1e-12 and w0[2] < 0  # pure rotation: a couple against ω > 0
    w = steady_wrench(g, np.array([0.5, 1e4, -0.5]))
    assert w[0, 1] > 0 and w[0, 2] < 0  # c~ > 0, ω > 0: F_y > 0, τ < 0 (contact.py's convention)
    assert w[1, 1] == pytest.approx(1.0, abs=1e-6)  # far CoR: a translation, all of μ f_n
    assert w[2, 1] == pytest.approx(-w[0, 1]) and w[2, 2] == pytest.approx(w[0, 2])
    assert np.all(np.abs(w[:, 0]) < 1e-12)  # no lateral force by symmetry


@pytest.mark.parametrize("shape", ["square", "polar"])
def test_coulomb_limits_on_every_cor(shape):
    rng = np.random.default_rng(5)
    for k in (2.0, 4.0, math.inf):
        g = contact_grid(15, shape, k)
        tau_grid = float(np.sum(g[:, 3] * np.hypot(g[:, 0], g[:, 1])))  # τ of a pure rotation / (μ f_n ρ)
        c = 10 ** rng.uniform(-3, 3, 60) * rng.choice([-1, 1], 60)
        w = steady_wrench(g, c)
        assert np.all(np.hypot(w[:, 0], w[:, 1]) <= 1.0 + 1e-12)  # |f_t| <= μ f_n (3)
        assert np.all(np.abs(w[:, 2]) <= tau_grid + 1e-12)  # |τ| <= τ_max (4)
        assert g[:, 3].sum() == pytest.approx(1.0)


# ---------------------------------------------------------------------------
# steady states by hand
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("f_n", [0.05, 0.4])
def test_pure_torsion_steady_sliding_by_hand(f_n):
    """τ = τ_max + σ1(0) ω with σ1(0) = π ρ⁴ β_A / 2 (17); the CoR at the centre."""
    cp = C.contact_params("small_resin_block")
    b = distributed_slider(object="small_resin_block", J=2e-7, mass=0.01)
    tmax = _grid_tau_max(b, cp, f_n)
    rho = cp.delta * f_n**cp.gamma
    s1 = math.pi * rho**4 * cp.beta_a / 2
    for tau in (1.3 * tmax, -2.0 * tmax):
        y, _ = _run(b, [0.0, tau, f_n], 400)
        w_hand = (abs(tau) - tmax) / s1 * math.copysign(1.0, tau)
        assert y[-1, OUT["omega"]] == pytest.approx(w_hand, rel=2e-3)
        assert y[-1, OUT["tau"]] == pytest.approx(tau, rel=1e-6)
        assert abs(y[-1, OUT["v_y"]]) < 1e-9 * abs(w_hand) and abs(y[-1, OUT["f_t"]]) < 1e-9
        assert y[-1, OUT["slide"]] > 0.95


@pytest.mark.parametrize("mass", [0.0, 0.2])
def test_pure_translation_steady_sliding_by_hand(mass):
    """f = μ f_n + β_A A v (the viscous law over the disc); no rotation."""
    cp = C.contact_params("aluminum_can")
    b = distributed_slider(object="aluminum_can", mass=mass)
    rng = np.random.default_rng(11)
    for f_n in rng.uniform(0.2, 8.0, 3):
        cc = cell_coefficients(grid_of(b), f_n, cp.mu, cp.sigma0, cp.sigma_z, cp.beta_a, cp.delta, cp.gamma)
        for f in (1.4 * cp.mu * f_n, -1.1 * cp.mu * f_n):
            # breakaway takes ~ σ_z/σ0 = 0.12 s (the bristles load through their damping)
            y, _ = _run(b, [f, 0.0, f_n], 800)
            v_hand = (abs(f) - cp.mu * f_n) / cc["B"].sum() * math.copysign(1.0, f)
            assert y[-1, OUT["v_y"]] == pytest.approx(v_hand, rel=1e-4)
            assert y[-1, OUT["f_t"]] == pytest.approx(f, rel=1e-6)
            assert abs(y[-1, OUT["omega"]]) < 1e-9
            assert abs(y[-1, OUT["c_tilde"]]) == 100.0  # a translation: CoR at infinity, clipped
            slip_rate = (y[-1, OUT["slip"]] - y[-2, OUT["slip"]]) / b.kernel.dt
            assert slip_rate == pytest.approx(-y[-1, OUT["v_y"]], rel=1e-6)  # slip = -∫v_y


def test_viscous_coefficient_matches_eq17_in_the_continuum():
    cp = C.ContactParams()
    for shape in ("square", "polar"):
        cc = cell_coefficients(contact_grid(41, shape, cp.k), 3.0, cp.mu, cp.sigma0, cp.sigma_z, cp.beta_a,
                               cp.delta, cp.gamma)
        for ct in (0.0, 0.7, 3.0):
            c = ct * cc["rho"]
            s1 = float(np.sum(cc["B"] * ((cc["x"] - c) ** 2 + cc["y"] ** 2)))
            ref = float(C.viscous_coefficient(3.0, c, cp))
            assert s1 == pytest.approx(ref, rel=2e-3 if ct else 1e-12)
        assert float(np.sum(cc["K"] * (cc["x"] ** 2 + cc["y"] ** 2))) == pytest.approx(cp.sigma0, rel=1e-12)


def test_sticks_inside_the_limit_surface():
    """A load inside the LS: the object stops (creep decays) and the sensor sees the load."""
    cp = C.contact_params("big_resin_block")
    b = distributed_slider(object="big_resin_block", J=5e-6, mass=0.05)
    g = grid_of(b)
    rng = np.random.default_rng(2)
    for _ in range(3):
        f_n = rng.uniform(0.5, 6.0)
        c = rng.uniform(-3, 3)
        rho = cp.delta * f_n**cp.gamma
        w = steady_wrench(g, c)
        a = rng.uniform(0.3, 0.8)
        f, tau = -a * w[1] * cp.mu * f_n, -a * w[2] * cp.mu * f_n * rho
        y, _ = _run(b, [f, tau, f_n], 1500)
        assert y[-1, OUT["f_t"]] == pytest.approx(f, rel=1e-4, abs=1e-9)
        assert y[-1, OUT["tau"]] == pytest.approx(tau, rel=1e-4, abs=1e-12)
        assert abs(y[-1, OUT["omega"]]) < 1e-4 and abs(y[-1, OUT["v_y"]]) < 1e-7
        assert abs(y[-1, OUT["slip"]]) < 0.05 * rho  # pre-sliding only


# ---------------------------------------------------------------------------
# symmetry, dissipation
# ---------------------------------------------------------------------------


def test_mirror_symmetries():
    """y -> -y: (f, τ) -> (-f, -τ) negates f_t, τ, ω, v_y and keeps c~;
    x -> -x: (f, τ) -> (f, -τ) negates τ, ω, c~ and keeps f_t, v_y; v_x, f_x stay 0."""
    rng = np.random.default_rng(7)
    for shape in ("square", "polar"):
        b = distributed_slider(object="plastic_bottle", mass=0.1, grid=shape, cells=11)
        for _ in range(2):
            f_n = rng.uniform(0.3, 5.0)
            lim = 0.85 * f_n
            f, tau = rng.uniform(-1.5, 1.5) * lim, rng.uniform(-1.5, 1.5) * lim * 0.003
            y0, _ = _run(b, [f, tau, f_n], 150)
            y1, _ = _run(b, [-f, -tau, f_n], 150)
            y2, _ = _run(b, [f, -tau, f_n], 150)
            sc = np.abs(y0).max(axis=0) + 1e-300
            for s in ("f_t", "tau", "omega", "v_y", "slip", "theta"):
                assert np.allclose(y1[:, OUT[s]], -y0[:, OUT[s]], atol=1e-9 * sc[OUT[s]])
            for s in ("tau", "omega", "theta"):
                assert np.allclose(y2[:, OUT[s]], -y0[:, OUT[s]], atol=1e-9 * sc[OUT[s]])
            for s in ("f_t", "v_y", "slip", "slide"):
                assert np.allclose(y2[:, OUT[s]], y0[:, OUT[s]], atol=1e-9 * sc[OUT[s]])
            moving = np.abs(y0[:, OUT["omega"]]) > 1e-6
            assert np.allclose(y1[moving, OUT["c_tilde"]], y0[moving, OUT["c_tilde"]], rtol=1e-6)
            assert np.allclose(y2[moving, OUT["c_tilde"]], -y0[moving, OUT["c_tilde"]], rtol=1e-6)
            for y in (y0, y1, y2):
                assert np.abs(y[:, OUT["v_x"]]).max() <= 1e-9 * (np.abs(y[:, OUT["v_y"]]).max() + 1e-12)
                assert np.abs(y[:, OUT["f_x"]]).max() <= 1e-9 * (np.abs(f) + 1e-12)


def test_dissipation_is_nonnegative():
    """The contact never returns more energy than it took: over every step at constant
    f_n, ∫ power dt − Δ(bristle energy) >= 0, for loads switching at random (slip and
    stick, reversals); and the continuous dissipation rate >= 0 at random states."""
    rng = np.random.default_rng(13)
    b = distributed_slider(object="small_resin_block", mass=0.1, cells=11)
    f_n = 1.5
    loads = rng.uniform(-1.6, 1.6, (12, 2)) * [0.7 * f_n, 0.7 * f_n * 0.002]
    y, _ = _run(b, lambda t: [*loads[int(t / 0.1) % 12], f_n], 1200)
    dt = b.kernel.dt
    step = y[1:, OUT["power"]] * dt - np.diff(y[:, OUT["energy"]])
    assert step.min() >= -1e-12 * np.abs(y[:, OUT["energy"]]).max()
    assert np.abs(y[:, OUT["omega"]]).max() > 0.01  # it did slide
    cp = C.contact_params("small_resin_block")
    cc = cell_coefficients(grid_of(b), f_n, cp.mu, cp.sigma0, cp.sigma_z, cp.beta_a, cp.delta, cp.gamma)
    ccm = np.column_stack([cc[k] for k in ("x", "y", "K", "D", "B", "F_c")])
    zmax = cc["F_c"] / cc["K"] / cc["rho"]
    for _ in range(50):
        V = rng.normal(size=3) * [1e-3, 1e-3, 0.5] * 10 ** rng.uniform(-4, 0)
        w = rng.normal(size=2 * len(zmax)) * np.repeat(zmax, 2) * rng.uniform(0.1, 2.0)
        assert nb_dissipation(V, w, cc["rho"], ccm, 1000.0) >= 0.0


# ---------------------------------------------------------------------------
# agreement with the reduced slider where both are valid
# ---------------------------------------------------------------------------


def test_agrees_with_the_reduced_slider_in_steady_sliding():
    """Load beyond the LS along the LS point of c~: both plants settle at the same
    ω and CoR (within the grid error), and both stick at a load inside it."""
    cp = C.contact_params("small_resin_block")
    J, m = 1e-5, 0.0
    dis = distributed_slider(object="small_resin_block", J=J, mass=m, cells=31, grid="polar")
    red = slider(object="small_resin_block", J=J, mass=m, c_tilde_max=50.0)
    for f_n, ct, k in ((2.0, 0.3, 1.25), (0.8, 1.2, 1.4), (4.0, -0.6, 1.2)):
        rho = cp.delta * f_n**cp.gamma
        fs, ts = C.ls_functions(ct, zeta=cp.zeta)
        f = k * fs * cp.mu * f_n * -np.sign(ct)
        tau = k * ts * cp.mu * cp.zeta * cp.delta * f_n ** (cp.gamma + 1)
        u = np.array([f, tau, f_n])
        yd, _ = _run(dis, u, 1500)
        # the reduced slider's steady slide from its own terms: z = g/σ0, τ_e = g + σ1 ω
        ct_r, c, g_r, s1, te, *_ = slider_terms(red.kernel.x0, u, red.kernel.p)
        yr = [None, None, math.copysign((abs(te) - g_r) / s1, te), None, ct_r]
        assert yd[-1, OUT["omega"]] == pytest.approx(yr[2], rel=0.03)
        assert yd[-1, OUT["c_tilde"]] == pytest.approx(yr[4], rel=0.03, abs=0.01)
        assert yd[-1, OUT["slip"]] / yd[-1, OUT["theta"]] == pytest.approx(yr[4] * rho, rel=0.03)


# ---------------------------------------------------------------------------
# the integration against an independent stiff integrator
# ---------------------------------------------------------------------------


def test_substeps_converge_to_scipy_lsoda():
    from scipy.integrate import solve_ivp

    cp = C.contact_params("small_resin_block")
    f_n, m, J, T = 2.0, 0.1, 7.4e-4, 0.3
    errs = []
    for nsub in (1, 4):
        b = distributed_slider(object="small_resin_block", mass=m, J=J, cells=5, substeps=nsub)
        g = grid_of(b)
        rho = cp.delta * f_n**cp.gamma
        w = steady_wrench(g, 0.5)
        load = -1.1 * np.array([0.0, w[1] * cp.mu * f_n, w[2] * cp.mu * f_n * rho])
        y, _ = _run(b, [load[1], load[2], f_n], int(round(T / b.kernel.dt)))
        if nsub == 1:
            cc = cell_coefficients(g, f_n, cp.mu, cp.sigma0, cp.sigma_z, cp.beta_a, cp.delta, cp.gamma)
            ccm = np.column_stack([cc[k] for k in ("x", "y", "K", "D", "B", "F_c")])
            n = len(g)

            def f(t, s):
                dV, dw = np.empty(3), np.empty(2 * n)
                nb_rhs(s[:3].copy(), s[3:].copy(), cc["rho"], ccm, m, J, load, 1000.0, dV, dw)
                return np.concatenate([dV, dw])

            sol = solve_ivp(f, (0, T), np.zeros(3 + 2 * n), method="LSODA", rtol=1e-8, atol=1e-13,
                            t_eval=np.arange(1, y.shape[0] + 1) * b.kernel.dt)
            ref = sol.y[2]
        errs.append(np.abs(y[:, OUT["omega"]] - ref).max() / np.abs(ref).max())
    assert errs[0] < 0.04 and errs[1] < 0.012
    assert errs[1] < 0.4 * errs[0]  # first order: 4 x the substeps, about 1/4 the error


# ---------------------------------------------------------------------------
# contract, drop-in, bad input
# ---------------------------------------------------------------------------


def test_block_contract_and_drop_in_names():
    b = distributed_slider()
    s = slider()
    assert list(b.input_labels) == list(s.input_labels)
    assert list(b.output_labels)[: len(s.output_labels)] == list(s.output_labels)
    assert b.dt == 0.001 and b.nstates == N_FIXED_STATES + 2 * grid_of(b).shape[0]
    assert not any(b.kernel.has_feedthrough(i) for i in range(b.kernel.noutputs))
    g = grid_of(b)
    assert g.shape[0] == 373 and g[:, 2].sum() == pytest.approx(math.pi, rel=1e-3)


def test_initial_twist_z0_is_the_reduced_z():
    """A stuck twist z0 held by its torque σ0 z0 (inside the LS) stays put, as in (1)-(2)."""
    cp = C.ContactParams()
    b = distributed_slider(z0=2e-5, cells=21)
    y, _ = _run(b, [0.0, cp.sigma0 * 2e-5, 5.0], 50)
    assert y[:, OUT["z"]] == pytest.approx(2e-5, rel=1e-6)
    assert np.abs(y[:, OUT["omega"]]).max() < 1e-9


def test_swap_plant_in_a_shipped_diagram():
    from slipsim import diagrams
    from slipsim.analysis.paper.plant_swap import swap_plant

    d = diagrams.load("slip_avoidance")
    d2 = swap_plant(d, "distributed", cells=11)
    assert d2.blocks["slider"].block_type == "distributed_slider"
    assert d2.blocks["slider"].param_values["mass"] == d.blocks["slider"].param_values["mass"]
    assert swap_plant(d, "reduced") is d
    with pytest.raises(ValueError, match="unknown plant"):
        swap_plant(d, "fem")


@pytest.mark.parametrize("kw, msg", [
    ({"cells": 20}, "must be odd"),
    ({"cells": 1}, "cells"),
    ({"grid": "hex"}, "grid"),
    ({"substeps": 0}, "substeps"),
    ({"dt": 0.0}, "must be > 0"),
    ({"mass": -1.0}, "mass"),
    ({"calm_substeps": 0}, "calm_substeps"),
    ({"calm_fraction": -0.1}, "calm_fraction"),
])
def test_bad_parameters_are_one_line_errors(kw, msg):
    with pytest.raises(ValueError, match=msg) as e:
        distributed_slider(**kw)
    assert "\n" not in str(e.value)


def test_contact_grid_bad_input():
    with pytest.raises(ValueError, match="integer >= 3"):
        contact_grid(2)
    with pytest.raises(ValueError, match="shape"):
        contact_grid(5, "hex")
    with pytest.raises(ValueError, match="'k'"):
        contact_grid(5, "square", 1.0)


# ---------------------------------------------------------------------------
# the distributed campaign (generator in analysis/paper/distributed_campaign.py)
# ---------------------------------------------------------------------------


def test_campaign_steady_load_by_hand():
    """The design's peak load is the plant's steady slide: pure torsion τ_max + σ1 ω,
    translation-like CoR f → μ f_n + viscous."""
    from slipsim.analysis.paper.distributed_campaign import steady_load

    cp = C.ContactParams()
    b = distributed_slider(cells=15)
    f_n, w = 1.7, 0.3
    rho = cp.delta * f_n**cp.gamma
    f, tau = steady_load(b, f_n, 0.0, w)
    assert abs(f) < 1e-12
    assert tau == pytest.approx(_grid_tau_max(b, cp, f_n) + math.pi * rho**4 * cp.beta_a / 2 * w, rel=1e-9)
    f2, tau2 = steady_load(b, f_n, -1e5, 1e-12)  # CoR far on -x, ω > 0: the centre moves along +y (slowly)
    assert f2 == pytest.approx(cp.mu * f_n, rel=1e-3) and f2 > 0


def test_campaign_design_bad_input():
    from slipsim.analysis.paper.distributed_campaign import design

    d = design(50, 3)
    assert d.f_n0.size == 50 and np.all((d.f_n0 >= 0.5) & (d.f_n0 <= 5.0))
    assert 0 < np.mean(d.fall > 0) < 1 and np.all(d.omega_peak > 0)
    for kw, msg in (({"n_manoeuvres": 0}, "manoeuvres"), ({"f_n_range": (2.0, 1.0)}, "f_n_range"),
                    ({"falling_share": 2.0}, "falling_share")):
        with pytest.raises(ValueError, match=msg):
            design(**{"n_manoeuvres": 5, **kw})


@pytest.mark.slow
def test_campaign_round_trip_and_observer_inside_the_saturation(tmp_path):
    from slipsim.analysis.paper.campaign import load_campaign, save_campaign
    from slipsim.analysis.paper.distributed_campaign import distributed_campaign
    from slipsim.analysis.paper.distributed_observer import regime_masks, regime_rmse
    from slipsim.analysis.paper.identification import PARAM_NAMES, ObserverCost

    c, ex = distributed_campaign(12, 4, cells=9)
    save_campaign(c, tmp_path / "d.csv")
    c2 = load_campaign(tmp_path / "d.csv")
    assert c2.n_manoeuvres == 12 and c2.truth()["mu"] == pytest.approx(0.47)
    assert np.allclose(c2.omega, c.omega, rtol=1e-8, atol=1e-12)
    truth = {k: c.meta[f"truth.{k}"] for k in PARAM_NAMES}
    r = regime_rmse(ObserverCost(c).omega_hat(truth) - c.omega, regime_masks(c, ex))
    assert r["|c~| <= 1.5"]["rmse"] < 0.05  # the reduced observer is right where its model holds
    assert r["|c~| > 1.5"]["rmse"] > 2 * r["|c~| <= 1.5"]["rmse"]  # and wrong beyond its CoR saturation


@pytest.mark.slow
@pytest.mark.parametrize("case", ["exp1", "exp2", "exp3", "exp4_full", "exp4_empty"])
def test_paper_experiment_holds_with_the_distributed_plant(case):
    from slipsim.analysis.paper import experiments as E

    m = {}
    for plant in ("reduced", "distributed"):
        r = E.run_case(case, plant=plant)
        m[plant] = E.measure_case(E._cases()[case], r)["hold"]
    assert m["distributed"]["f_n"] == pytest.approx(m["reduced"]["f_n"], rel=0.01)
    assert m["distributed"]["S"] == pytest.approx(0.8, abs=0.01)


@pytest.mark.slow
def test_exp1_holds_with_the_distributed_plant_given_the_cor_deadband():
    """Without the estimator's tau_deadband the plant's inertial couple J ω̇ flips the
    side of the saturated CoR (τ ≈ 0.7 N·mm) and the loop hunts; with it, it holds."""
    from slipsim.analysis.paper import experiments as E

    r = E.run_case("exp1", plant="distributed", params={"cor.tau_deadband": 0.0033})
    h = E.measure_case(E._cases()["exp1"], r)["hold"]
    assert h["f_n"] == pytest.approx(5.0, rel=0.01) and h["S"] == pytest.approx(0.8, abs=0.01)


# ---------------------------------------------------------------------------
# calm stepping: 1 substep while the contact barely moves, the full substeps otherwise
# ---------------------------------------------------------------------------


def _calm_case(rng, b, cp):
    """A seeded load ramp (inside or beyond the LS, either twist sign), f_n constant or falling."""
    g = grid_of(b)
    f_n0 = float(np.exp(rng.uniform(np.log(0.5), np.log(8.0))))
    c = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.0, 3.0))
    a = float(rng.uniform(0.3, 1.3))
    fall = float(rng.choice([0.0, 0.4]))
    w = steady_wrench(g, c)

    def u(t):
        s = min(t / 0.3, 1.0)
        f_n = f_n0 * (1.0 - fall * s)
        rho0 = cp.delta * f_n0**cp.gamma
        return [-s * a * w[1] * cp.mu * f_n0, -s * a * w[2] * cp.mu * f_n0 * rho0, f_n]

    return u, a


def test_calm_stepping_agrees_with_the_full_substeps():
    """Generated loads of both signs, in stick and in gross sliding, f_n constant or falling:
    the calm steps (1 substep) change f_t, τ by < 0.5 % of the peak and ω by < 1 % of its peak
    against every step at 8 substeps; they are taken in stick, and never while sliding."""
    cp = C.contact_params("small_resin_block")
    rng = np.random.default_rng(11)
    kw = dict(object="small_resin_block", cells=9, mass=0.02)
    calm = distributed_slider(**kw)
    full = distributed_slider(calm_substeps=8, **kw)
    ns = list(OUT).index("energy") + 2  # the 'substeps' output
    shares, ends_calm = [], []
    for _ in range(6):
        u, a = _calm_case(rng, calm, cp)
        yc, _ = _run(calm, u, 500)
        yf, _ = _run(full, u, 500)
        for sig in ("f_t", "tau"):
            k = OUT[sig]
            assert np.abs(yc[:, k] - yf[:, k]).max() <= 5e-3 * np.abs(yf[:, k]).max() + 1e-12
        k = OUT["omega"]
        assert np.abs(yc[:, k] - yf[:, k]).max() <= 1e-2 * np.abs(yf[:, k]).max() + 1e-9
        assert np.all(yf[:, ns] == 8)
        fast = np.abs(yf[:, OUT["omega"]]) * yf[:, OUT["rho"]] > 1e-6
        assert np.all(yc[fast, ns] == 8)
        shares.append(np.mean(yc[:, ns] == 1))
        ends_calm.append(np.all(yc[-100:, ns] == 1))
    # the calm path is used: at the start of every ramp, and through a settled stick
    assert min(shares) > 0.02 and any(ends_calm)


# ---------------------------------------------------------------------------
# the observer check's inputs and its regime RMSE
# ---------------------------------------------------------------------------


def test_regime_rmse_leaves_out_diverged_manoeuvres():
    from types import SimpleNamespace

    from slipsim.analysis.paper.distributed_observer import diverged_manoeuvres, diverged_samples, regime_rmse

    rng = np.random.default_rng(5)
    camp = SimpleNamespace(manoeuvre=np.repeat(np.arange(10), 100))
    wh = rng.normal(0.0, 0.02, 1000)
    wh[210] = np.nan  # manoeuvre 2 diverged to NaN, manoeuvre 7 to a huge finite value
    wh[750] = 5e3
    assert diverged_manoeuvres(camp, wh) == [2, 7]
    ex = diverged_samples(camp, wh)
    m = {"all": np.ones(1000, bool), "half": np.arange(1000) < 500}
    r = regime_rmse(wh, m, ex)
    assert r["all"]["rmse"] == pytest.approx(math.sqrt(np.mean(wh[~ex] ** 2)))
    assert r["all"]["n"] == 800 and r["all"]["n_excluded"] == 200 and r["half"]["n"] == 400


def test_observer_check_inputs_bad_files_are_one_line_errors(tmp_path):
    from slipsim.analysis.paper.distributed_observer import load_extras, read_params

    (tmp_path / "p.yaml").write_text("mu: 0.5\nbeta_a: 1e9\n")
    with pytest.raises(ValueError, match="expected the parameters"):
        read_params(tmp_path / "p.yaml")
    (tmp_path / "q.yaml").write_text("mu: 0.5\nbeta_a: 1e9\nsigma0: 1\nsigma_z: 0.1\ndelta: 0.002\ngamma: 0.2\n")
    assert read_params(tmp_path / "q.yaml")["delta"] == 0.002
    np.savez(tmp_path / "e.npz", c_tilde=np.zeros(3))
    with pytest.raises(ValueError, match="not a campaign extras file"):
        load_extras(tmp_path / "e.npz", 3)


@pytest.mark.slow
def test_observer_check_reuses_its_campaign_and_reads_identified_params(tmp_path):
    from slipsim.analysis.paper.distributed_observer import observer_check

    r1 = observer_check(tmp_path, n_manoeuvres=6, seed=3, cells=5, substeps=2, identify=False)
    (tmp_path / "p.yaml").write_text("".join(f"{k}: {v!r}\n" for k, v in r1["truth"].items()))
    r2 = observer_check(tmp_path, reuse=True, params_file=tmp_path / "p.yaml")
    assert r2["n_samples"] == r1["n_samples"] and r2["cells"] == 5 and r2["substeps"] == 2
    # the truth read back as "identified" parameters: the same RMSE, zero recovery error
    assert r2["identified"]["regimes"]["all"]["rmse"] == pytest.approx(r1["truth_cmax_1.5"]["all"]["rmse"])
    assert max(abs(v) for v in r2["identified"]["relative_error"].values()) < 1e-12
    assert (tmp_path / "observer_regimes.png").stat().st_size > 10_000
