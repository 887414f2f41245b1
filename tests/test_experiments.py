"""The paper's experiments (issue 5): load design, diagrams, holds, pivoting, the can.

The load design is checked against the contact functions it inverts; the shipped
diagrams are checked to carry the designed loads; then every experiment is run
once (module fixture, about 10 s) and the physics the paper reports is asserted:
S settles at S̄_a = 0.8 and the grasp force equals the quasi-static force of the
load in every hold; pivoting lowers the force exponentially, turns the bottle
toward the vertical, raises c~ past 1 and stops; the empty can is held with less
than 0.5 N, the full can with at least 15× more, without slipping.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from slipsim.analysis.paper import design_loads as D
from slipsim.analysis.paper import experiments as E
from slipsim.blocks.paper import contact as C

CASES = {c.key: c for e in E.EXPERIMENTS for c in e.cases}


# ---------------------------------------------------------------------------
# load design (no simulation)
# ---------------------------------------------------------------------------


def test_design_exp1_almost_pure_force_gives_5N_with_saturated_cor():
    d = D.design_exp1()
    contact = C.contact_params("big_resin_block")
    assert d.l_cog == D.LEVER_ALMOST_ZERO == pytest.approx(2e-4)
    assert d.tau == pytest.approx(d.f_t * 2e-4)
    assert d.f_n == pytest.approx(5.0, rel=1e-9)
    # the lever is small enough for the estimator to saturate (virtual CoR beyond 1.5) ...
    assert d.c_tilde == pytest.approx(1.5)
    assert abs(C.estimate_cor(d.f_t, d.tau, 5.0, contact, 100.0)) > 2.5
    # ... and with c~ = 1.5 the force is linear in the load: tau = 0 gives f_n in
    # closed form, f_n = 1.5 f_t / (S mu (zeta tau* + 1.5 f*)); the 0.2 mm lever
    # adds tau to |y| = |tau - c f_t|, so the same 5 N needs less f_t
    f, t = C.ls_functions(1.5)
    ft0 = 5.0 * 0.8 * contact.mu * (0.6354 * t + 1.5 * f) / 1.5
    assert D.load_for_grasp_force(5.0, contact)[0] == pytest.approx(ft0, rel=1e-6)
    rho = C.contact_radius(5.0, contact)
    assert d.f_t == pytest.approx(ft0 * 1.5 * rho / (1.5 * rho + 2e-4), rel=1e-6)


def test_design_exp2_hits_both_targets():
    d = D.design_exp2()
    contact = C.contact_params("small_resin_block")
    assert d.f_n == pytest.approx(5.0, rel=1e-9)
    assert abs(C.estimate_cor(d.f_t, d.tau, 5.0, contact, 1.5)) == pytest.approx(0.4, rel=1e-6)
    # S = 0.8 at that force (37)
    assert C.slippage_indicator_static(d.f_t, d.tau, 5.0, contact, 1.5) == pytest.approx(0.8, rel=1e-6)
    assert d.mass == pytest.approx(2 * d.f_t / 9.81)
    assert d.l_cog == pytest.approx(d.tau / d.f_t)


def test_design_exp3_keeps_reported_torque_and_cor():
    d = D.design_exp3()
    contact = C.contact_params("plastic_bottle")
    assert d.tau == pytest.approx(0.015)
    assert abs(C.estimate_cor(d.f_t, d.tau, d.f_n, contact, 1.5)) == pytest.approx(0.3, rel=1e-6)
    assert d.f_n == pytest.approx(11.315, abs=0.01)


def test_bottle_paper_numbers_are_inconsistent_under_the_model():
    k = D.bottle_consistency()
    # any two of (tau 15 N*mm, c~ 0.3, f_n 16 N) contradict the third
    assert k["tau_c03_fn16"] == pytest.approx(0.02316, rel=1e-3)  # not 0.015
    assert k["ctilde_tau15_fn16"] == pytest.approx(0.7315, rel=1e-3)  # not 0.3
    assert k["fn_tau15_c03"] == pytest.approx(11.315, rel=1e-3)  # not 16
    contact = C.contact_params("plastic_bottle")
    assert C.quasi_static_grasp_force(k["f_t_c03_fn16"], k["tau_c03_fn16"], contact, 0.8, 1.5) == pytest.approx(16.0)


def test_design_exp4_can_forces():
    full, empty = D.design_exp4(True), D.design_exp4(False)
    assert full.f_n == pytest.approx(8.9027, abs=1e-3)
    assert empty.tau == pytest.approx(0.24 * 2e-4)  # "almost zero": the 0.2 mm lever
    assert empty.c_tilde == pytest.approx(1.5)
    assert empty.f_n == pytest.approx(0.4155, abs=1e-3)
    # with tau = 0 exactly it would be 0.380 N
    can = C.contact_params("aluminum_can")
    assert C.quasi_static_grasp_force(0.24, 0.0, can, 0.8, 1.5) == pytest.approx(0.3803, abs=1e-3)
    # the paper's 0.32 N is the Coulomb limit f_t / mu, i.e. S ~ 1, not 0.8
    assert 0.24 / C.contact_params("aluminum_can").mu == pytest.approx(0.32)
    assert full.f_n / empty.f_n > 15.0


def test_design_bad_input_named():
    contact = C.contact_params("big_resin_block")
    with pytest.raises(ValueError, match="f_n"):
        D.load_for_grasp_force(-1.0, contact)
    with pytest.raises(ValueError, match="lever"):
        D.load_for_grasp_force(5.0, contact, lever=-1e-4)
    with pytest.raises(ValueError, match="c_tilde"):
        D.sigma_of_ctilde(0.0, contact)
    with pytest.raises(ValueError, match="f_t"):
        D.torque_for_ctilde(0.0, 0.4, contact)
    with pytest.raises(ValueError, match="unknown experiment case"):
        E.load_case("exp9")


@pytest.mark.parametrize("key", list(CASES))
def test_diagram_carries_the_designed_load(key):
    """The numbers written in the YAML are the design's (4 significant digits)."""
    case = CASES[key]
    d = E.load_case(case)
    load = d.blocks["load"].param_values
    des = D.all_designs()[key]
    assert load["mass"] == pytest.approx(des.mass, rel=2e-4)
    assert load["l_cog"] == pytest.approx(des.l_cog, rel=2e-4, abs=1e-9)
    assert d.blocks["slider"].param_values["object"] == des.obj == case.obj
    f_t = load["share"] * load["mass"] * load["gravity"]
    qs = C.quasi_static_grasp_force(f_t, f_t * load["l_cog"], C.contact_params(case.obj), 0.8, 1.5)
    assert qs == pytest.approx(des.f_n, rel=1e-3)


@pytest.mark.parametrize("key", list(CASES))
def test_diagram_slider_carries_the_finger_share_of_the_mass(key):
    """The slider's inertia about the CoR is J + mass c^2 with mass = object mass x share
    (blocks/slider.py, R2) and J the authors' I_o: no translation-equivalent J."""
    d = E.load_case(CASES[key])
    load, slider = d.blocks["load"].param_values, d.blocks["slider"].param_values
    assert slider["mass"] == pytest.approx(load["mass"] * load["share"], rel=2e-4)
    assert slider["J"] == pytest.approx(7.4e-4)
    # no disturbance pulse stands in for a missing break-away (exp. 3 pivots unaided)
    if key == "exp3":
        assert len(load["pulses"]) == 0


# ---------------------------------------------------------------------------
# the experiments, run once
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def runs():
    return E.run_all()


@pytest.mark.parametrize("key", list(CASES))
def test_run_completes(runs, key):
    assert key not in runs["errors"], runs["errors"][key]
    assert key in runs["measures"]


@pytest.mark.parametrize("key", list(CASES))
def test_hold_settles_at_quasi_static_force(runs, key):
    m = runs["measures"].get(key)
    assert m is not None, runs["errors"].get(key)
    h = m["hold"]
    assert abs(h["S"] - 0.8) < 0.02, h
    assert abs(h["qs_rel_err"]) < 0.03, h


@pytest.mark.parametrize("key", list(CASES))
def test_estimator_and_plant_agree_on_the_cor_side(runs, key):
    """The CoR estimator's c~ has the plant's sign from the lift on: otherwise y (20)
    is mirrored and a side change makes an omega_hat artefact (exp1_big_resin.yaml)."""
    m = runs["measures"].get(key)
    assert m is not None, runs["errors"].get(key)
    assert m["cor_side_agreement"] > 0.99, m["cor_side_agreement"]


def test_exp1_observer_sees_the_slip_of_the_disturbances(runs):
    """With the CoR on the same side, omega_hat follows the plant's omega in the pushes
    (the paper's velocity peaks), no artefact from a side change of the estimator."""
    r, c = runs["results"]["exp1"], CASES["exp1"]
    m = (r.t >= c.disturb[0]) & (r.t <= c.disturb[1])
    w, wh = np.max(np.abs(r["slider.omega"][m])), np.max(np.abs(r["observer.omega_hat"][m]))
    assert w > 1e-3  # the pushes make it slide
    # rel 0.35: the plant's CoR saturates at 10 (Coulomb's limit), the paper's estimator at
    # 1.5, so in a push that breaks the contact loose (omega ~ 1 rad/s) omega_hat reads ~30 % low
    assert wh == pytest.approx(w, rel=0.35)


def test_exp1_exp2_hold_the_paper_values(runs):
    """The two resin blocks: 5 N after the lift, c~ saturated at 1.5 / at 0.4 (the design)."""
    h1, h2 = runs["measures"]["exp1"]["hold"], runs["measures"]["exp2"]["hold"]
    assert h1["f_n"] == pytest.approx(5.0, rel=0.01) and h1["c_tilde"] == pytest.approx(1.5, abs=1e-6)
    assert h2["f_n"] == pytest.approx(5.0, rel=0.01) and h2["c_tilde"] == pytest.approx(0.4, abs=0.01)
    # the disturbances are answered: the force rises above its hold value
    assert runs["measures"]["exp1"]["f_n_peak_dist"] > 1.2 * h1["f_n"]


def test_exp3_no_force_jump_after_pivoting(runs):
    """Issue #10 part 3: after the pivot ends f_n stays within what the swing needs (was
    23.0 N at 16.0 s from 3.3 N: the C_d state built while pivoting) and S <= 1."""
    r = runs["results"]["exp3"]
    t, mode = r.t, r["supervisor.mode"]
    i_end = np.nonzero(np.diff(mode) < 0)[0][0] + 1
    after = t >= t[i_end]
    assert r["finger.f_n"][after].max() < 7.0
    assert r["indicator.S"][after].max() <= 1.0 + 1e-9
    assert np.all(r["cd.f_cd"][mode > 0] == 0.0)  # the filter is at rest while out of the loop


def test_post_pivot_hold_settles(runs):
    m = runs["measures"].get("exp3")
    assert m is not None, runs["errors"].get("exp3")
    ph = m["post_hold"]
    assert abs(ph["S"] - 0.8) < 0.02, ph
    assert abs(ph["qs_rel_err"]) < 0.03, ph


def test_pivoting_exp3(runs):
    m = runs["measures"].get("exp3")
    assert m is not None, runs["errors"].get("exp3")
    p = m["pivot"]
    assert p["pivoted"] and p["ended"], p
    assert p["t_pivot_start"] == pytest.approx(11.5, abs=0.01)
    # c~ rises from about 0.3 past the threshold 1
    assert m["hold"]["c_tilde"] == pytest.approx(0.3, abs=0.02)
    assert p["c_tilde_end"] > 1.0
    # the force decreases exponentially while pivoting
    assert p["f_n_end"] < 0.7 * p["f_n_start"], p
    assert p["decay_r2"] > 0.9, p
    # the bottle turns toward the vertical
    assert p["phi_end_deg"] < 0.5 * p["phi_start_deg"], p
    # and the force stops decreasing when pivoting ends
    assert p["f_n_min_after"] > 0.9 * p["f_n_end"], p


def test_can_empty_held_light_without_slip(runs):
    empty = runs["measures"]["exp4_empty"]["hold"]
    assert empty["f_n"] < 0.5
    assert abs(empty["slip"]) < 1e-4, empty["slip"]  # contact centre moved < 0.1 mm


def test_can_full_needs_15x_the_empty_force(runs):
    full, empty = runs["measures"]["exp4_full"]["hold"], runs["measures"]["exp4_empty"]["hold"]
    assert full["f_n"] >= 15.0 * empty["f_n"]


def test_can_full_held_without_slip(runs):
    full = runs["measures"]["exp4_full"]["hold"]
    assert abs(full["slip"]) < 1e-4, full["slip"]  # contact centre moved < 0.1 mm
    assert full["c_tilde"] == pytest.approx(0.77, abs=0.05)  # still the load the paper measured


def test_summary_rows_and_files(runs, tmp_path):
    rows = E.summary_rows(runs["measures"], runs["errors"])
    by = {(r["experiment"], r["quantity"]): r for r in rows}
    r = by[("exp1", "f_n")]
    assert r["paper"] == 5.0
    assert r["rel_diff"] == pytest.approx(r["sim"] / 5.0 - 1.0)
    assert by[("exp4", "ratio")]["paper"] == pytest.approx(25.0)
    assert "cannot" in by[("exp3", "f_n")]["note"]
    paths = E.write_summary(tmp_path, runs["measures"], runs["timing"], runs["errors"])
    data = json.loads(paths["json"].read_text())
    assert len(data["rows"]) == len(rows)
    md = paths["md"].read_text()
    body = [ln for ln in md.splitlines() if ln.startswith("| ")][1:]  # skip the header row
    assert len(body) == len(rows)
    assert all(math.isfinite(v) for v in runs["timing"].values())


def test_cor_estimator_keeps_side_of_saturated_cor():
    """Near pure translation the CoR's side must not follow the sign of a tiny torque
    (found running exp. 1 and the empty can: see blocks/cor_estimator.py)."""
    from slipsim.blocks.paper.cor_estimator import cor_estimator

    k = cor_estimator(object="aluminum_can", c_tilde_max=1.5).kernel
    x = k.x0.copy()
    out, y = np.empty(1), np.empty(3)
    sides = []
    # f_t = 0.24 N, f_n = 0.38 N: any |tau| < ~0.05 N*mm leaves c~ saturated
    # (a torque below side_tol g = 0.005 g, about 3e-6 N*m here, keeps the side)
    for tau in (0.0, -1e-9, 2e-9, -3e-8, 1e-8, -2e-6, 5e-7):
        u = np.array([0.24, tau, 0.38])
        k.output(0.0, x, u, k.p, y)
        sides.append(np.sign(y[0]))
        assert abs(y[0]) == pytest.approx(1.5)
        k.step(0.0, x, u, k.p, out)
        x = out.copy()
    assert set(sides) == {-1.0}  # the side of the first (tau = 0) sample, kept
    # a torque large enough to put the CoR inside the limit moves it to the other side
    u = np.array([0.24, -2e-4, 0.38])
    k.output(0.0, x, u, k.p, y)
    assert 0.0 < y[0] < 1.5
