"""analysis.robustness: maps agree with single-point analysis; the linear model agrees
with the nonlinear multi-rate simulation."""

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


def test_gain_map_points_equal_single_point_analysis(hold):
    d, op = hold
    kp = np.array([1.0, 4.0, 12.0, 30.0])
    ki = np.array([2.0, 10.0, 60.0])
    m = rb.gain_map(d, op, kp, ki, progress=False)
    assert m["affine"] and m["points"] == 12
    for i, j in [(1, 1), (2, 0), (3, 2)]:
        dd = d.with_params({"pi.k_p": float(kp[i]), "pi.k_i": float(ki[j])})
        ld = linearize_diagram(dd, op)
        Phi, _ = ld.monodromy()
        assert m["radius"][i, j] == pytest.approx(np.max(np.abs(np.linalg.eigvals(Phi))), rel=1e-9)
        r = analyze_loop(ld, "f_ref", types=rb.types_of(dd))
        assert m["stable"][i, j] == r.margins["stable"]
        if r.margins["stable"]:
            assert m["pm"][i, j] == pytest.approx(r.margins["pm"], abs=0.5)
            assert m["gm"][i, j] == pytest.approx(r.margins["gm"], rel=0.02)
    # the paper's gains hold at 1 N; a 30 x larger k_p does not
    assert m["stable"][1, 1] and not m["stable"][3, 1]
    with pytest.raises(ValueError, match="kp"):
        rb.gain_map(d, op, [], [1.0], progress=False)


def test_cd_map_small(hold):
    d, op = hold
    c = rb.cd_map(d, op, [10.0], [250.0, 5.0], [7.0], progress=False)
    assert c["points"] == 1 and np.isnan(c["radius"][0, 1, 0])  # z_cd <= p_cd skipped
    assert c["stable"][0, 0, 0]
    with pytest.raises(ValueError, match="k_cd"):
        rb.cd_map(d, op, [-1.0], [250.0], [7.0], progress=False)


def test_sinusoid_at_crossover_matches_sampled_data_L(hold):
    d, op = hold
    rows = rb.sinusoid_check(d, op, [42.0], settle=1.0, periods=3)
    r = rows[0]
    assert abs(r["gain_err"]) < 0.10 and abs(r["phase_err"]) < 10.0
    # the continuous idealisation misses the phase the rates cost (~27 deg here)
    Lc = analyze_loop(linearize_diagram(d, op, continuous=True), "f_ref", types=rb.types_of(d), kind="continuous").L
    ph_c = np.degrees(np.angle(Lc(1j * 42.0)))
    assert abs(((r["phase_meas"] - ph_c) + 180) % 360 - 180) > 15.0


def test_harmonic_response_is_exact_where_lifting_is_and_fixes_fast_openings(hold):
    d, op = hold
    ld = linearize_diagram(d, op)
    w = np.array([1.0, 10.0, 42.0, 100.0])
    L = ld.sampled_loop("ref_filter.y -> gripper.f_ref")
    H, Tr = ld.harmonic_response("ref_filter.y -> gripper.f_ref", w)
    assert Tr == pytest.approx(0.02)
    # (the returned L has its PI integrator snapped to z = 1 from 1 - 1.7e-10: 1e-8 at 1 rad/s)
    np.testing.assert_allclose(H, L(np.exp(1j * w * L.dt)), rtol=1e-7)
    # at S (read at 500 Hz) the loop is periodic: the measured fundamental follows L_00
    r = rb.sinusoid_check(d, op, [42.0], opening="S", settle=1.0, periods=3, amplitude=0.002)[0]
    assert abs(r["gain_err"]) < 0.10 and abs(r["phase_err"]) < 10.0
    # while the ZOH-held (Simulink-style) L at S is off by tens of degrees there
    Ls = ld.sampled_loop("indicator.S -> pi.S")
    zoh = np.degrees(np.angle(Ls(np.exp(1j * 42.0 * Ls.dt))))
    assert abs(((zoh - r["phase_meas"]) + 180) % 360 - 180) > 20.0


@pytest.mark.slow
def test_sinusoid_below_near_above_crossover(hold):
    d, op = hold
    for opening, amp in (("f_ref", 0.02), ("S", 0.002)):
        rows = rb.sinusoid_check(d, op, [10.0, 42.0, 100.0], opening=opening, settle=2.0, periods=3, amplitude=amp)
        for r in rows:
            print(opening, r)
            assert abs(r["gain_err"]) < 0.10 and abs(r["phase_err"]) < 10.0


@pytest.mark.slow
def test_map_predictions_in_time(hold):
    """The map's stability boundary at k_i = 10 (bisection on the monodromy radius),
    checked in the nonlinear multi-rate run started at the hold and kicked by a
    small force pulse."""
    d, op = hold

    def radius(kp):
        Phi, _ = linearize_diagram(d.with_params({"pi.k_p": kp, "pi.k_i": 10.0}), op).monodromy()
        return np.max(np.abs(np.linalg.eigvals(Phi)))

    a, b = 4.0, 60.0
    assert radius(a) < 1.0 < radius(b)
    while b - a > 0.01:
        c = 0.5 * (a + b)
        a, b = (c, b) if radius(c) < 1.0 else (a, c)
    base = rb.start_at_hold(d, op).with_params({"load.pulses": [[0.5, 0.1, 0.05, 0.0]]})

    def swing(kp):
        r = diagrams.simulate(base.with_params({"pi.k_p": kp, "pi.k_i": 10.0}), duration=5.0)
        f, t = r["finger.f_n"], r.t
        return np.ptp(f[(t > 1.0) & (t < 2.0)]), np.ptp(f[t > 4.0])

    early, late = swing(4.0)  # the paper's gains: the push dies out
    assert late < 1e-4 and late < early / 100
    early, late = swing(0.9 * a)  # just inside the boundary: decays, slowly
    assert late < early / 10
    early, late = swing(1.1 * a)  # just outside: a sustained oscillation
    assert late > 0.05 and late > 0.5 * early


def test_plant_mu_error_moves_the_true_indicator_not_the_margins():
    u = rb.uncertainty(diagrams.load("slip_avoidance"), f_n=1.0, l_cog=0.002, t=12.0, mu=(0.8, 0.85, 1.0, 1.2),
                       beta_a=(1.0,), mass=(1.0,), progress=False)
    by = {r["mu_factor"]: r for r in u["rows"]}
    # the controller regulates its model's S to 0.8; g scales with mu, so the real
    # object sits at S_true ~ 0.8 / factor (the S_a = 0.8 margin covers -20 % mu)
    for fac, r in by.items():
        assert r["S_true"] == pytest.approx(0.8 / fac, rel=0.01)
        assert r["f_n"] == pytest.approx(1.0, rel=1e-6)  # same model, same load: same force
    # while the object sticks (S_true < 1) the linear loop does not see the plant's
    # mu; at -20 % (S_true = 1.0) the plant sits at breakaway, so that corner is not
    # a hold and its margins differ (R3: the bristle bound makes it break away)
    assert by[0.85]["pm"] == pytest.approx(by[1.2]["pm"], abs=0.1)
    assert u["worst"]["S_true_max"] == pytest.approx(1.0, rel=0.01)
