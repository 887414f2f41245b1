"""The slip-avoidance loop of Figure 6 closed in plain python-control.

Every block in its continuous form (dt = 0), wired by signal name with
``control.interconnect`` and simulated with ``control.input_output_response``:

    load -> slider -> cor_estimator -> observer -> slip_indicator -> pi_s --+
                                          |                                 |
                                          +-> cd_filter -> abs -----> grasp_sum
                                                                            |
    slider.f_n <- finger <- gripper_controller <----------------------------+

The load (0.2 kg, CoG 5 mm off the grasp axis, half on this finger) is carried by the
table until t = 0.2 s and moves onto the finger over 0.3 s. The loop starts at 1 N,
the object slips while the dynamic term C_d and the PI raise the force, then the PI
settles S at S_a = 0.8: the grasp force must be the quasi-static force of
``blocks.contact.quasi_static_grasp_force`` for the final load within 2 %.

The contact is Table 1 (cardboard), the paper's identification contact, for which
the observer sees slip quickly (l sigma1 ~ 560 1/s at 5 N).
"""

import warnings

import control as ct
import numpy as np
import pytest

from slipsim.blocks import registry
from slipsim.blocks.paper.contact import contact_params, quasi_static_grasp_force


def build_loop(contact=None, mass=0.2, l_cog=0.005):
    R = registry()
    kw = dict(contact or {})
    blocks = [
        R["load"].factory(name="load", mass=mass, l_cog=l_cog, supported_until_lift=True, t_lift=0.2,
                          transfer_time=0.3),
        R["slider"].factory(name="slider", **kw),
        R["cor_estimator"].factory(name="cor", dt=0, **kw),
        R["observer"].factory(name="obs", dt=0, **kw),
        R["slip_indicator"].factory(name="ind", dt=0, **kw),
        R["pi_s"].factory(name="pi", dt=0, f_init=1.0),
        R["cd_filter"].factory(name="cd", dt=0),
        R["abs"].factory(name="abs", dt=0),
        R["grasp_sum"].factory(name="sum", dt=0),
        R["gripper_controller"].factory(name="ctrl", dt=0),
        R["finger"].factory(name="finger", f0=1.0),
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # unused outputs (phi, slip, ...) are fine
        sys = ct.interconnect(
            blocks,
            connections=[
                ["load.theta", "slider.theta"],
                ["slider.f_ext", "load.f_ext"], ["slider.tau_ext", "load.tau_ext"],
                ["slider.f_n", "finger.f_n"],
                ["cor.f_t", "slider.f_t"], ["cor.tau", "slider.tau"], ["cor.f_n", "finger.f_n"],
                ["obs.y", "cor.y"], ["obs.f_n", "finger.f_n"], ["obs.c_tilde", "cor.c_tilde"],
                ["ind.z_hat", "obs.z_hat"], ["ind.f_n", "finger.f_n"], ["ind.c_tilde", "cor.c_tilde"],
                ["pi.S", "ind.S"], ["pi.f_track", "pi.f_pi"],
                ["cd.omega_hat", "obs.omega_hat"], ["abs.u", "cd.f_cd"],
                ["sum.f_ns", "pi.f_pi"], ["sum.f_nd", "abs.y"],
                ["ctrl.f_ref", "sum.f_ref"], ["ctrl.f_meas", "finger.f_n"],
                ["finger.v_cmd", "ctrl.v_cmd"],
            ],
            inplist=["load.a_lift", "pi.mode"],
            inputs=["a_lift", "mode"],
            outlist=["finger.f_n", "ind.S", "slider.omega", "obs.omega_hat", "load.f_ext", "load.tau_ext",
                     "slider.theta", "cor.c_tilde", "slider.c_tilde"],
            outputs=["f_n", "S", "omega", "omega_hat", "f_ext", "tau_ext", "theta", "c_tilde_hat", "c_tilde"],
        )
    x0 = np.concatenate([b.x0 for b in blocks if b.nstates])
    return sys, x0


def test_slip_avoidance_reaches_quasi_static_grasp_force():
    sys, x0 = build_loop()
    assert sys.nstates == 9
    T = np.linspace(0.0, 8.0, 801)
    r = ct.input_output_response(sys, T, np.zeros((2, T.size)), X0=x0, solve_ivp_method="LSODA",
                                 solve_ivp_kwargs=dict(rtol=1e-6, atol=1e-9))
    y = {n: r.outputs[i] for i, n in enumerate(sys.output_labels)}
    f_ext, tau_ext = y["f_ext"][-1], y["tau_ext"][-1]
    assert f_ext == pytest.approx(0.5 * 0.2 * 9.81)
    f_qs = float(quasi_static_grasp_force(f_ext, tau_ext, contact_params(), s_ref=0.8, c_tilde_max=1.5))
    assert 5.0 < f_qs < 10.0
    # the lift made the object slip (observer saw it), then the loop held it
    assert y["omega"].max() > 1e-3
    assert np.max(np.abs(y["omega_hat"] - y["omega"])[T > 0.6]) < 1e-3
    assert abs(y["omega"][-1]) < 1e-5
    # final grasp force = quasi-static force at S = 0.8 (measured 0.3 % below after 8 s)
    assert y["f_n"][-1] == pytest.approx(f_qs, rel=0.02)
    assert y["S"][-1] == pytest.approx(0.8, abs=0.01)
    # the estimated CoR is the plant's once the object is held
    assert y["c_tilde_hat"][-1] == pytest.approx(y["c_tilde"][-1], abs=1e-3)
    assert np.all(y["f_n"] >= 0.0)
