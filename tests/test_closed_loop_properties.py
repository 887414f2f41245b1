"""Issue #10 part 1: the closed loop holds generated loads at the quasi-static force.

Cases from :mod:`closed_loop_cases` (every Table 2 object, 0.05-1.5 kg, CoG levers
0-20 mm with a third below 1 mm and some exactly 0, lever angles all round, pushes
and twists of both signs after the lift, the estimator saturated at the paper's 1.5
or at the plant's 10, sensor noise on some). Properties:

* noiseless: the mean grasp force of the last 2 s equals
  ``quasi_static_grasp_force`` of the final load (estimator's saturation) within
  1 %; the plant's own S (its CoR, saturation 10) equals the contact model's S of
  that load at that force within 0.02, and is 0.8 +- 0.02 wherever the estimator's
  CoR is not saturated (a saturated 1.5 reads a near translation's S up to 5 % low
  against the plant: blocks/paper/slider.py, "Coulomb's limit");
* with noise (the sensor's default, loads >= 2 N; the estimator computes |c~| from the
  wrench low-passed over ``cor.tau_cor`` = 0.5 s, blocks/paper/cor_estimator.py): the
  same properties two-sided with the noise's tolerance: the force within
  ``NOISY_F_TOL`` = 2.5 % of the quasi-static one, the plant's S within 0.02 of the
  contact model's at that force and within ``NOISY_S_TOL`` = 0.025 of 0.8 (or the
  saturated band). Why 2.5 %: the mean of f_n over the 2 s window of a noisy hold is
  itself random (the PI integrates the noise of S, whose slow part a 2 s mean does
  not remove); over 5 noise seeds its standard deviation was 0.4 % (case 129, a
  4.9 mm lever), 0.5 % (137) and 0.8 % (136, a 0.12 mm lever), so 3 sigma of the worst
  is 2.4 %; S moves by about S x that (0.02), plus the noiseless 0.005.
  Before tau_cor (the paper's (13) on each sample) 14 of the 56 noisy holds were more
  than 3 % above the quasi-static force, up to 2.59x (module docstring of the estimator).

The loop's PI uses the share rule (``pi.f_nd_input``, blocks/paper/pi.py): with
the paper's PI heavy loads stay in a stick-slip limit cycle (tested below).

17 cases in the default suite (~15 s), 235 behind ``slow``.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from closed_loop_cases import draw, loop_diagram, measure  # noqa: E402

SAT_S_MAX = 0.8 * 1.052 / 1.0011 + 0.02  # S of the plant when a saturated 1.5 reads 0.8 at tau = 0
NOISY_F_TOL = 0.025  # 3 sigma of the 2 s mean of a noisy hold (module docstring)
NOISY_S_TOL = 0.025  # 0.8 x NOISY_F_TOL (S ~ 1/f_n near the hold) + 0.005


def hold_errors(m, c_tilde_max, noise):
    """The properties of the module docstring not met by measure() ``m`` (empty: all hold)."""
    f_tol, s_tol = (NOISY_F_TOL, NOISY_S_TOL) if noise else (0.01, 0.02)
    bad = []
    if not noise and not m["steady"]:  # with noise f_n wanders: its drift is no test of a hold
        bad.append("not steady")
    if abs(m["f_n"] / m["f_qs"] - 1.0) > f_tol:
        bad.append(f"f_n/f_qs {m['f_n'] / m['f_qs']:.4f}")
    if abs(m["S_plant"] - m["S_plant_model"]) >= 0.02:
        bad.append(f"S_plant {m['S_plant']:.4f} vs the model's {m['S_plant_model']:.4f}")
    if not m["est_saturated"] or c_tilde_max >= 10.0:
        if abs(m["S_plant"] - 0.8) >= s_tol:
            bad.append(f"S_plant {m['S_plant']:.4f}")
    elif not 0.8 - s_tol < m["S_plant"] < SAT_S_MAX + (s_tol - 0.02):
        bad.append(f"S_plant {m['S_plant']:.4f} (saturated)")
    if abs(m["tau"]) > 0.01 * 0.0025 * m["f_n"] and m["side_agree"] <= 0.99:  # below, either side gives |y|
        bad.append(f"side agrees {m['side_agree']:.3f}")
    return bad


def _check(i):
    case = draw(i)
    m = measure(case)
    assert not hold_errors(m, case.c_tilde_max, case.noise), f"case {i}: {case} -> {m}: {hold_errors(m, case.c_tilde_max, case.noise)}"


# default subset: the first 13 generated cases and one of each former failure of issue #10
# (89: a sliding pendulum through tau = 0 stopped the integrator; 123: open fingers under
# noise made the observer NaN; 139: a 0.99 kg bottle in a limit cycle with the paper's PI;
# 136: a noisy near-translation, 0.124 mm lever, held at 2.59x the quasi-static force
# before tau_cor)
DEFAULT = list(range(13)) + [89, 123, 136, 139]


@pytest.mark.parametrize("i", DEFAULT)
def test_hold_equals_quasi_static_force(i):
    _check(i)


@pytest.mark.slow
@pytest.mark.parametrize("i", [i for i in range(252) if i not in DEFAULT])
def test_hold_equals_quasi_static_force_slow(i):
    _check(i)


def test_paper_pi_holds_a_heavy_load_in_a_limit_cycle():
    """The paper's PI (no share rule) on case 139 (0.99 kg bottle, CoG on the grasp axis): the
    force still sweeps between the slip point and the C_d peak at 40 s with f_pi near 0 (the
    integrator unwinds at up to k_i S_a = 8 N/s while C_d carries the force, rises at only
    k_i (1 - S_a) = 2 N/s); the share rule settles it at the quasi-static force."""
    from slipsim import diagrams

    case = draw(139)
    for share, settled in ((False, False), (True, True)):
        r = diagrams.simulate(loop_diagram(share).with_params(case.params()), duration=40.0)
        m = r.t >= 36.0
        f = r["finger.f_n"][m]
        if settled:
            assert np.ptp(f) < 0.01 * f.mean()
        else:
            assert np.ptp(f) > 0.3 * f.mean() and r["pi.f_pi"][m].mean() < 0.2 * f.mean()


@pytest.mark.parametrize("mu", [0.64, 0.66, 0.69])
def test_plant_mu_below_the_controllers_slides_to_the_end(mu):
    """Issue #10's Monte-Carlo reproducer (exp. 1, load.mass 0.51 kg, diagram seed 1334373093):
    with the plant's mu 19-25 % below the controllers' 0.85 the run stopped at t = 19-22 s
    ("more than 100000 substeps", slider.omega). The controller holds its own S at 0.8, the
    plant's is 0.8 x 0.85 / mu > 1: the object must slide, and the run must go on."""
    from slipsim import diagrams
    from slipsim.analysis.paper.experiments import load_case

    d = load_case("exp1").with_params({"slider.mu": mu, "load.mass": 0.51}).replace(seed=1334373093)
    r = diagrams.simulate(d)
    assert r.t[-1] == pytest.approx(25.0)
    slip = r["slider.slip"]
    assert abs(slip[-1] - slip[r.t >= 20.0][0]) > 5e-4  # still sliding over the last 5 s (m)
    assert abs(r["indicator.S"][r.t >= 23.0].mean() - 0.8) < 0.05  # the controller reads its hold


@pytest.mark.slow
@pytest.mark.parametrize("i", [129, 136, 137])
def test_noisy_tolerance_is_three_sigma_of_the_seed_spread(i):
    """NOISY_F_TOL is 3 sigma of the 2 s mean of a noisy hold: over 5 noise seeds the
    force ratio's standard deviation stays below NOISY_F_TOL / 3 and every seed is within
    the tolerance (129: a 4.9 mm lever; 136: a 0.124 mm near-translation; 137: a lever
    that swings near the vertical)."""
    import dataclasses

    case = draw(i)
    ratios = []
    for seed in range(5):
        case_s = dataclasses.replace(case)
        p = case_s.params()
        p["sensor.seed"] = 7001 + seed
        case_s.params = lambda p=p: p  # the same case with another noise seed
        m = measure(case_s)
        ratios.append(m["f_n"] / m["f_qs"])
    assert np.std(ratios) < NOISY_F_TOL / 3, ratios
    assert np.all(np.abs(np.array(ratios) - 1.0) <= NOISY_F_TOL), ratios
