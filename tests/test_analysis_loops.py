"""analysis.loops and the linear model of the Figure 6 loop at a hold."""

import math
import warnings

import control
import numpy as np
import pytest

from slipsim import diagrams
from slipsim.analysis.linear import operating_point as opm
from slipsim.analysis.linear.linearize import block_jacobians, linearize_diagram
from slipsim.analysis.linear.loops import analyze_loop, margins, resolve_opening
from slipsim.analysis.linear.robustness import types_of

warnings.simplefilter("ignore")


def test_margins_of_a_textbook_loop():
    L = control.ss(control.tf([4.0], [1.0, 3.0, 2.0, 0.0]))  # 4 / (s (s+1) (s+2))
    m = margins(L, np.logspace(-3, 3, 20000))
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(L)
    assert m["gm"] == pytest.approx(gm, rel=1e-4) and m["pm"] == pytest.approx(pm, abs=0.05)
    assert m["w_pc"] == pytest.approx(wpc, rel=1e-4) and m["w_c"] == pytest.approx(wgc, rel=1e-4)
    assert m["delay_margin"] == pytest.approx(math.radians(pm) / wgc, rel=1e-3)
    dm = control.disk_margins(L, np.logspace(-3, 3, 20000))
    assert m["disk_alpha"] == pytest.approx(dm[0], rel=1e-6)
    assert m["Ms"] == pytest.approx(1.0 / sm, rel=1e-3) and m["stable"]
    # gain 2 beyond the gain margin (1.5): unstable, and the margins say so
    m2 = margins(4.0 * L, np.logspace(-3, 3, 2000))
    assert not m2["stable"] and m2["gm"] < 1


@pytest.fixture(scope="module")
def holds():
    d0 = diagrams.load("slip_avoidance")
    return {f: opm.hold_point(d0, f_n=f, l_cog=0.002, t=12.0) for f in (1.0, 5.0)}


def test_block_jacobians_match_python_control_where_smooth():
    sl = diagrams.load("slip_avoidance").blocks["slider"]
    x, u = [2e-4, 0.05, 0.0, 0.0], [1.7, 3e-3, 4.0]  # slipping: |omega| is smooth there
    A, B, C, D, ev = block_jacobians(sl, x, u)
    lin = control.linearize(sl.iosys(), x, u, eps=1e-7)  # a diagram block is plain: its python-control form
    np.testing.assert_allclose(A, lin.A, rtol=1e-4, atol=1e-6 * np.abs(A).max())
    np.testing.assert_allclose(D, lin.D, rtol=1e-4, atol=1e-9)
    assert not ev


def test_interconnection_agrees_with_control_interconnect(holds):
    d, op = holds[1.0]
    ldc = linearize_diagram(d, op, continuous=True)
    keep = {n for n, b in ldc.blocks.items() if b.inputs}  # sources are constants: no deviation
    systems = [ldc.blocks[n].ss() for n in keep]
    conns = [[f"{dd[0]}.{dd[1]}", f"{s[0]}.{s[1]}"] for s, dd in ldc.connections if s[0] in keep]
    ic = control.interconnect(systems, connections=conns, inplist=[], outlist=[], check_unused=False)
    theirs = np.sort_complex(np.linalg.eigvals(ic.A))
    mine = ldc.continuous_closed_loop_poles()
    for p in mine:  # every pole of the loop's cycles is a pole of the whole interconnection
        assert np.min(np.abs(theirs - p)) < 1e-6 * max(1.0, abs(p))


def test_loop_gain_scales_with_one_over_f_n(holds):
    rows = {}
    for f, (d, op) in holds.items():
        ld = linearize_diagram(d, op)
        types = types_of(d)
        # static slope of (37) at the hold: dS/df_n = -S_a (1 + gamma) / f_n
        ind = d.blocks["indicator"]
        A, B, C, D, _ = block_jacobians(ind, op.x["indicator"], op.u["indicator"])
        assert D[0, 1] * f == pytest.approx(-0.8 * (1 + 0.254), rel=1e-6)
        r = analyze_loop(ld, "f_ref", types=types)
        rows[f] = (r, ld.gain_margin_exact(r.opening)[1])
    (r1, g1), (r5, g5) = rows[1.0], rows[5.0]
    # same dynamics, loop gain x 1/5: the exact gain margin grows 5 x
    assert g5 / g1 == pytest.approx(5.0, rel=0.02)
    w = 1e-2
    assert abs(r1.L(np.exp(1j * w * r1.L.dt))) / abs(r5.L(np.exp(1j * w * r5.L.dt))) == pytest.approx(5.0, rel=0.05)
    # lifted L at the 50 Hz opening: its Nyquist-plot gain margin is the exact one
    assert r1.margins["gm"] == pytest.approx(g1, rel=1e-3)
    assert r1.margins["stable"] and r1.margins["pm"] < r5.margins["pm"]


def test_rates_cost_phase_at_crossover(holds):
    d, op = holds[1.0]
    types = types_of(d)
    rs = analyze_loop(linearize_diagram(d, op), "f_ref", types=types)
    rc = analyze_loop(linearize_diagram(d, op, continuous=True), "f_ref", types=types, kind="continuous")
    lost = rc.margins["pm"] - rs.margins["pm"]
    delay = math.radians(lost) / rs.margins["w_c"]
    # half a 50 Hz sample (ZOH of the gripper command) plus the 500 Hz stages
    assert 0.008 < delay < 0.016
    assert rs.L.dt == pytest.approx(0.02)


def test_named_openings_and_zero_loop(holds):
    d, op = holds[1.0]
    ld = linearize_diagram(d, op)
    types = types_of(d)
    assert resolve_opening(ld, types, "S") == "indicator.S -> pi.S"
    assert resolve_opening(ld, types, "omega_hat") == "observer.omega_hat -> cd.omega_hat"
    r = analyze_loop(ld, "omega_hat", types=types)  # regularised |.|: C_d path is cut at a hold
    assert r.margins["zero_loop"] and r.margins["gm"] == math.inf
    r = analyze_loop(linearize_diagram(d, op, kinks="plus"), "omega_hat", types=types, kinks="plus")
    assert not r.margins["zero_loop"] and r.margins["stable"]
    with pytest.raises(ValueError, match="no connection"):
        analyze_loop(ld, "cd.f_cd -> pi.S", types=types)
    with pytest.raises(ValueError, match="kind"):
        analyze_loop(ld, "S", types=types, kind="bilinear")
