"""Generated closed-loop cases for the property tests of issue #10 (not a test module).

One case is the paper's slip-avoidance loop (``diagrams/paper/exp2_small_resin.yaml``:
lift 1 s -> 3 s, the PI, C_d, the gripper; by default with the PI's share rule,
``pi.f_nd_input``, which the paper's PI lacks: without it 10 of the 240 slow
loads, 0.7-1.4 kg, stay in a stick-slip limit cycle, :func:`loop_diagram`) with a load, object, disturbances,
estimator saturation and sensor noise drawn by a seeded generator, so every case is
reproducible from its index. :func:`measure` runs it and returns what the
properties need: the mean grasp force over the last 2 s, the quasi-static force of
the *final* load (``contact.quasi_static_grasp_force`` with the estimator's
saturation, the force the loop must settle at), the plant's own S there (its own CoR
and saturation) and the fraction of samples where estimator and plant put the CoR on
the same side.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from slipsim.blocks.paper import contact as C
from slipsim.blocks.paper.cor_estimator import side_band_for_noise

OBJECTS = ("big_resin_block", "small_resin_block", "plastic_bottle", "aluminum_can")
F_N_MAX = 40.0  # N: cases needing more are redrawn (the gripper's range, a sane hold)
F_N_MIN = 1.0  # N: lighter holds are redrawn (see draw: known failures below it)
DURATION = 16.0  # s: lift 1 -> 3 s, disturbances before 8 s, the last 2 s measured
STD = (0.1 / 3, 0.002 / 3, 0.1 / 3)  # the sensor block's default noise (N, N*m, N)
TAU_SIDE = 0.1  # s: the side filter a noisy diagram uses (blocks/paper/cor_estimator.py)
TAU_COR = 0.5  # s: the low-pass of the wrench |c~| is computed from with noise (cor_estimator.py, tau_cor)


@dataclass
class LoopCase:
    index: int
    obj: str
    mass: float  # kg
    lever: float  # m
    phi0: float  # rad
    pulses: list = field(default_factory=list)  # [t0 (s), duration (s), force (N), torque (N*m)]
    c_tilde_max: float = 1.5
    noise: bool = False

    def params(self) -> dict:
        p = {"load.mass": self.mass, "load.l_cog": self.lever, "load.phi0": self.phi0,
             "load.pulses": [list(r) for r in self.pulses], "slider.mass": 0.5 * self.mass,
             "cor.c_tilde_max": self.c_tilde_max}
        for b in ("slider", "cor", "observer", "indicator"):
            p[f"{b}.object"] = self.obj
        if self.noise:
            p.update({"sensor.std_f_t": STD[0], "sensor.std_tau": STD[1], "sensor.std_f_n": STD[2],
                      "sensor.seed": 1000 + self.index, "cor.tau_side": TAU_SIDE,
                      "cor.tau_cor": TAU_COR,
                      "cor.tau_deadband": side_band_for_noise(STD[1], tau_side=TAU_SIDE)})
        return p


def static_load(case: LoopCase, phi: float) -> tuple[float, float]:
    """(f_t, tau) per finger of the hanging object at lever angle phi (load block's map)."""
    w = 0.5 * case.mass * 9.81
    return w, w * case.lever * math.sin(phi)


def draw(index: int) -> LoopCase:
    """Case ``index`` of the generator (seeded by the index; redrawn until it is holdable)."""
    rng = np.random.default_rng([10, index])
    while True:
        obj = OBJECTS[rng.integers(len(OBJECTS))]
        mass = float(math.exp(rng.uniform(math.log(0.05), math.log(1.5))))
        r = rng.uniform()
        if r < 0.1:
            lever = 0.0  # exactly on the CoG: tau = 0, the CoR's side is a convention
        elif r < 0.45:
            lever = float(rng.uniform(0.0, 1e-3))  # sub-millimetre levers: a saturated CoR
        else:
            lever = float(rng.uniform(1e-3, 20e-3))
        phi0 = float(rng.uniform(-math.pi, math.pi))
        cp = C.contact_params(obj)
        f_t, tau = static_load(LoopCase(index, obj, mass, lever, phi0), phi0)
        f_qs = float(C.quasi_static_grasp_force(f_t, tau, cp, c_tilde_max=1.5))
        tau_max = float(C.max_torque(f_qs, cp))
        pulses = []
        for _ in range(rng.integers(0, 3)):  # pushes and twists of both signs, up to half the hold's limits
            t0 = float(rng.uniform(4.0, 7.2))
            pulses.append([t0, float(rng.uniform(0.2, 0.5)), float(rng.choice([-1, 1]) * rng.uniform(0, 0.5) * f_t),
                           float(rng.choice([-1, 1]) * rng.uniform(0.0, 0.5) * tau_max)])
        # sensor noise only where it is small against the load (f_qs >= 2 N: std_f_t < 2 % of f_t);
        # lighter noisy holds wander and can stop the integrator (reported in issue #10's note)
        noise = bool(rng.uniform() < 0.3) and f_qs >= 2.0
        case = LoopCase(index, obj, mass, lever, phi0, pulses, float(rng.choice([1.5, 10.0])), noise)
        # the torque only falls as the object swings toward the vertical: phi0 is the worst
        # below 1 N (a 77 g can held with tau = 0: dropped, f_n 0.21 N for 0.60 N; an
        # integrator failure at 2 s) the loop fails: reported in issue #10's note, not hidden
        if F_N_MIN <= f_qs and 1.5 * f_qs < F_N_MAX:
            return case


def _steady(r, m) -> bool:
    f = r["finger.f_n"][m]
    half = f.size // 2  # the mean drifts < 0.2 % between the halves (noise moves f_n itself)
    return bool(np.ptp(r["load.phi"][m]) < 1e-3 and abs(f[:half].mean() - f[half:].mean()) < 2e-3 * f.mean())


_LOOPS: dict = {}


def loop_diagram(share: bool = True):
    """The exp. 2 loop; ``share``: its PI unwinds only its share of a force excess.

    With ``share`` the PI gets ``f_nd_input: true`` and the dynamic part
    ``switch.f_nd`` (blocks/paper/pi.py, "share rule"); without it the PI is the
    paper's, which with C_d (35)-(36) holds heavy loads in a stick-slip limit cycle.
    """
    if share not in _LOOPS:
        import yaml

        from slipsim import diagrams
        from slipsim.analysis.paper.experiments import load_case

        raw = load_case("exp2").to_dict()
        if share:
            raw["blocks"]["pi"].setdefault("params", {})["f_nd_input"] = True
            raw["connections"].append("switch.f_nd -> pi.f_nd")
        _LOOPS[share] = diagrams.load(yaml.safe_dump(raw, sort_keys=False), name=f"exp2_share_{share}")
    return _LOOPS[share]


def measure(case: LoopCase, share: bool = True) -> dict:
    """Run the case (loop of :func:`loop_diagram`); the hold measures of the module docstring."""
    from slipsim import diagrams

    d = loop_diagram(share).with_params(case.params())
    for dur in (DURATION, 2.5 * DURATION):
        r = diagrams.simulate(d, duration=dur)
        m = r.t >= dur - 2.0
        # a load that slipped in rotation during the lift swings back under friction, and
        # the PI then climbs at most k_i (1 - S) N/s: the hold is measured once it is
        # static (phi moves < 1 mrad, mean f_n < 0.2 % over the last 2 s)
        if _steady(r, m):
            break
    cp = C.contact_params(case.obj)
    f_n = r["finger.f_n"][m]
    f_t, tau = static_load(case, float(r["load.phi"][-1]))
    steady = _steady(r, m)
    ct_plant = r["slider.c_tilde"][m]
    g = C.max_friction_torque(f_n, ct_plant * C.contact_radius(f_n, cp), cp)
    s_plant = cp.sigma0 * np.abs(r["slider.z"][m]) / g
    ct_est = r["cor.c_tilde"][m]
    f_mean = float(np.mean(f_n))
    return {
        "f_n": f_mean,
        "f_qs": float(C.quasi_static_grasp_force(f_t, tau, cp, s_ref=0.8, c_tilde_max=case.c_tilde_max)),
        "S_plant": float(np.mean(s_plant)),
        "S_plant_model": float(C.slippage_indicator_static(f_t, tau, f_mean, cp, c_tilde_max=10.0)),
        "S_est": float(np.mean(r["indicator.S"][m])),
        "side_agree": float(np.mean(np.sign(ct_est) == np.sign(ct_plant))),
        "est_saturated": bool(np.mean(np.abs(ct_est) >= case.c_tilde_max - 1e-12) > 0.5),
        "tau": tau,
        "f_t": f_t,
        "swing": abs(float(r["load.phi"][-1]) - case.phi0),
        "steady": steady,
    }
