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

12 cases in the default suite (~15 s), 240 behind ``slow``.
"""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from closed_loop_cases import draw, measure  # noqa: E402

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
        assert m["S_plant"] < 0.83, what
    if side_matters:
        assert m["side_agree"] > 0.99, what


# default subset: the first 12 generated cases but 11 (noisy 0.76 kg block: the integrator
# stops at 2.04 s, a known failure reported in issue #10's note; it stays in the slow set)
@pytest.mark.parametrize("i", [i for i in range(13) if i != 11])
def test_hold_equals_quasi_static_force(i):
    _check(i)


@pytest.mark.slow
@pytest.mark.parametrize("i", [11] + list(range(13, 252)))
def test_hold_equals_quasi_static_force_slow(i):
    _check(i)
