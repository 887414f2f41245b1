"""Every analysis command completes, writes its results first, reports corners
without a hold as such (table, JSON, figure) and writes strict JSON."""

import json
import math
import warnings

import pytest

from slipsim import diagrams
from slipsim.analysis.linear import operating_point as opm
from slipsim.analysis.linear.report import from_json, json_ready
from slipsim.cli import main

warnings.simplefilter("ignore")

SHIPPED = ("slip_avoidance", "pivoting", "exp1_big_resin", "exp2_small_resin", "exp3_bottle_pivoting",
           "exp4_can_empty", "exp4_can_full")


def _no_number_strings(v, where=""):
    if isinstance(v, dict):
        for k, x in v.items():
            if k != "infinite":
                _no_number_strings(x, f"{where}.{k}")
    elif isinstance(v, list):
        for i, x in enumerate(v):
            _no_number_strings(x, f"{where}[{i}]")
    else:
        assert not (isinstance(v, str) and v.strip().lower() in ("inf", "+inf", "-inf", "nan", "infinity")), where


def _strict(path):
    """Parse as RFC 8259 JSON: NaN/Infinity rejected, no number written as a string."""
    data = json.loads(path.read_text(), parse_constant=lambda c: pytest.fail(f"{path.name}: non-JSON constant {c}"))
    _no_number_strings(data)
    return data


def test_json_ready_round_trip():
    data = {"gm": math.inf, "pm": 45.0, "w_pc": math.nan, "rows": [{"gm_db": -math.inf}], "grid": [1.0, math.inf]}
    enc = json.loads(json.dumps(json_ready(data), allow_nan=False))
    assert enc["gm"] is None and enc["infinite"] == {"gm": "+inf"} and enc["w_pc"] is None
    assert enc["rows"][0]["infinite"] == {"gm_db": "-inf"} and enc["grid"] == [1.0, None]
    back = from_json(enc)
    assert back["gm"] == math.inf and back["rows"][0]["gm_db"] == -math.inf and "infinite" not in back


def test_analyze_every_option_reports_no_hold_corners(tmp_path, capsys):
    rc = main(["analyze", "slip_avoidance", "--open", "f_ref", "--open", "omega_hat", "--uncertainty",
               "-o", str(tmp_path)])
    assert rc == 0
    out = capsys.readouterr().out
    m = _strict(tmp_path / "margins.json")
    assert m["hold"] and set(m["loops"]) == {"f_ref", "omega_hat"}
    # at the omega_hat opening the regularised |.| gives an identically zero loop:
    # the worst rule is a +-1 slope, and that is what the figures draw
    assert m["loops"]["omega_hat"]["worst_rule"] in ("plus", "minus")
    reg = m["loops"]["omega_hat"]["by_rule"]["regularized"][0]
    assert reg["zero_loop"] and reg["gm"] is None and reg["infinite"]["gm"] == "+inf"
    for name in ("bode_f_ref.png", "bode_omega_hat.png", "nyquist_omega_hat.png", "sensitivity_omega_hat.png",
                 "uncertainty.png"):
        assert (tmp_path / name).stat().st_size > 5000, name
    assert "bode_omega_hat.png" in m["figures"]
    u = _strict(tmp_path / "uncertainty.json")
    no_hold = [r for r in u["rows"] if not r["hold"]]
    # mu 20 % below the controller's model at S_a = 0.8: the real object is at breakaway
    assert no_hold and all(r["mu_factor"] == 0.8 and r["S_true"] >= 1.0 and "slips" in r["reason"] for r in no_hold)
    assert all(r["hold"] and r["S_true"] < 1.0 for r in u["rows"] if r["mu_factor"] > 0.8)
    assert len(u["worst"]["no_hold"]) == len(no_hold) and not u["worst"]["all_hold"]
    assert "no hold (it slips" in out and "corners without a hold" in out


def test_analyze_writes_margins_before_figures(tmp_path, monkeypatch):
    from slipsim.analysis.linear import fig_analysis

    def broken(*a, **k):
        raise OSError("figure failed")

    monkeypatch.setattr(fig_analysis, "bode_figure", broken)
    rc = main(["analyze", "slip_avoidance", "--kinks", "regularized", "-o", str(tmp_path / "out")])
    assert rc == 2  # the figure's error is reported ...
    assert not (tmp_path / "out").exists()  # ... nothing that looks complete where the result goes (#19) ...
    (kept,) = tmp_path.glob("out.incomplete-*")
    m = _strict(kept / "margins.json")  # ... but the margins, written before it, are kept aside
    assert m["loops"]["f_ref"]["by_rule"]["regularized"][0]["stable"]


def test_analyze_a_plant_past_breakaway_is_no_hold(tmp_path, capsys):
    d = diagrams.load("slip_avoidance")
    mu = opm.contact_of(d).mu
    rc = main(["analyze", "slip_avoidance", "--set", f"slider.mu={0.75 * mu}", "-o", str(tmp_path)])
    assert rc == 0
    assert "no hold: it slips" in capsys.readouterr().out
    m = _strict(tmp_path / "margins.json")
    assert m["hold"] is False and "slips" in m["reason"]
    rc = main(["sweep", "slip_avoidance", "--set", f"slider.mu={0.75 * mu}", "--no-progress", "-o", str(tmp_path)])
    assert rc == 0 and _strict(tmp_path / "map_kp_ki.json")["hold"] is False


def test_sweep_log_grid_and_strict_json(tmp_path):
    rc = main(["sweep", "exp2_small_resin", "--kp", "0.5:40:5:log", "--ki", "1:200:4", "--cd", "--kcd", "1:100:3:log",
               "--zcd", "50:500:2:log", "--pcd", "7:7:1", "--no-progress", "-o", str(tmp_path)])
    assert rc == 0
    m = _strict(tmp_path / "map_kp_ki.json")
    assert m["points"] == 20 and "gm" in m["null_means"]
    c = _strict(tmp_path / "map_cd.json")
    assert c["points"] == 6
    from slipsim.analysis.linear.fig_analysis import _scale
    import numpy as np

    assert _scale(np.geomspace(0.5, 40, 5)) == "log" and _scale(np.linspace(1, 200, 4)) == "linear"


@pytest.mark.slow
def test_envelope_rows_and_total_static_gain(tmp_path):
    assert main(["analyze", "slip_avoidance", "--envelope", "0.5,16", "--kinks", "regularized",
                 "-o", str(tmp_path)]) == 0
    env = _strict(tmp_path / "envelope.json")
    assert len(env) == 8 and all(r["hold"] for r in env)
    assert (tmp_path / "envelope.png").stat().st_size > 5000
    # dS/df_n is the loop's total static gain: near, not equal to, the partial -(1 + gamma) S_a / f_n
    r = next(r for r in env if abs(r["f_n"] - 0.5) < 1e-6)
    assert -1.1 * 1.254 * 0.8 / 0.5 < r["dS_dfn"] < -0.8 * 1.254 * 0.8 / 0.5
    assert abs(r["dS_dfn"] / (-1.254 * 0.8 / 0.5) - 1) > 1e-3


def _every_option(f, tmp_path, extra=()):
    base = ["analyze", f, *extra, "-o", str(tmp_path / "a")]
    assert main(base) == 0
    assert main(base[:-2] + ["--open", "S", "--open", "omega_hat", "--uncertainty", "--envelope", "0.3,3,12",
                             "-o", str(tmp_path / "b")]) == 0
    for sub in ("a", "b"):
        m = _strict(tmp_path / sub / "margins.json")
        assert "hold" in m
    assert main(["sweep", f, *extra, "--cd", "--no-progress", "-o", str(tmp_path / "c")]) == 0
    _strict(tmp_path / "c" / "map_kp_ki.json")


@pytest.mark.slow
@pytest.mark.parametrize("f", SHIPPED)
def test_every_command_completes_on_every_shipped_diagram(f, tmp_path):
    _every_option(f, tmp_path)
    assert main(["analyze", f, "--from-sim", "-o", str(tmp_path / "d")]) == 0


@pytest.mark.slow
@pytest.mark.parametrize("mass", [0.02, 2.0])
def test_every_command_completes_with_a_lighter_and_a_heavier_object(mass, tmp_path):
    _every_option("slip_avoidance", tmp_path, extra=("--mass", str(mass)))


@pytest.mark.slow
@pytest.mark.parametrize("obj", ["big_resin_block", "small_resin_block", "plastic_bottle", "aluminum_can"])
def test_analyze_completes_for_every_table2_object(obj, tmp_path):
    assert main(["analyze", "exp2_small_resin", "--object", obj, "--open", "S", "-o", str(tmp_path)]) == 0
    assert _strict(tmp_path / "margins.json")["hold"] in (True, False)


def test_hold_from_simulation_has_a_neutral_mode_not_an_instability():
    """At the end of a run the object has turned (theta != 0), so the load depends
    on theta: any angle is a hold, a closed-loop eigenvalue at z = 1 that the
    loop cannot move. Stable (the other modes), with margins, not 'unstable'."""
    from slipsim.analysis.linear.linearize import linearize_diagram
    from slipsim.analysis.linear.loops import analyze_loop
    from slipsim.analysis.linear.robustness import types_of

    d = opm.noiseless(diagrams.load("slip_avoidance"))
    op = opm.from_simulation(d, duration=12.0)  # after the lift, before the pushes
    assert abs(op["slider.theta"]) > 1e-4
    ld = linearize_diagram(d, op)
    r = analyze_loop(ld, "f_ref", types=types_of(d))
    assert r.margins["neutral_modes"] == 1 and r.margins["stable"] and math.isfinite(r.margins["disk_alpha"])
    k_low, k_high = ld.gain_margin_exact(r.opening)
    assert k_high == pytest.approx(r.margins["gm"], rel=1e-3)
