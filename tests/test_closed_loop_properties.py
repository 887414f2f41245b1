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
* with noise (the sensor's default, loads >= 2 N): the side of the CoR agrees with the
  plant's, the force is not below the quasi-static one by more than 3 % and the
  plant's S is at most 0.83 (noise rectified by |C_d| only adds force; the mean
  over 2 s of a noisy hold wanders by about 2 %).

The loop's PI uses the share rule (``pi.f_nd_input``, blocks/paper/pi.py): with
the paper's PI heavy loads stay in a stick-slip limit cycle (tested below).

16 cases in the default suite (~15 s), 236 behind ``slow``.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from closed_loop_cases import draw, loop_diagram, measure  # noqa: E402

SAT_S_MAX = 0.8 * 1.052 / 1.0011 + 0.02  # S of the plant when a saturated 1.5 reads 0.8 at tau = 0


def _check(i):
    case = draw(i)
    m = measure(case)
    what = f"case {i}: {case} -> {m}"
    if not case.noise:  # with noise f_n wanders: its drift is no test of a hold
        assert m["steady"], what
    side_matters = abs(m["tau"]) > 0.01 * 0.0025 * m["f_n"]  # below this, either side gives the same |y|
    if not case.noise:
        assert m["f_n"] == pytest.approx(m["f_qs"], rel=0.01), what
        assert abs(m["S_plant"] - m["S_plant_model"]) < 0.02, what
        if not m["est_saturated"] or case.c_tilde_max >= 10.0:
            assert abs(m["S_plant"] - 0.8) < 0.02, what
        else:
            assert 0.78 < m["S_plant"] < SAT_S_MAX, what
    else:
        assert m["f_n"] > 0.97 * m["f_qs"], what
        # a saturated 1.5 reads a near translation's S low, with noise as without (the
        # noisy holds at plant S 0.838-0.842 are that: S_est 0.800, S_plant equal to the
        # contact model's S at the held force within 3e-4)
        s_max = SAT_S_MAX if (m["est_saturated"] and case.c_tilde_max < 10.0) else 0.83
        assert m["S_plant"] < s_max, what
    if side_matters:
        assert m["side_agree"] > 0.99, what


# default subset: the first 13 generated cases and one of each former failure of issue #10
# (89: a sliding pendulum through tau = 0 stopped the integrator; 123: open fingers under
# noise made the observer NaN; 139: a 0.99 kg bottle in a limit cycle with the paper's PI)
DEFAULT = list(range(13)) + [89, 123, 139]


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
