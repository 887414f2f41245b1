"""Speed of the contact mechanics (blocks/contact.py).

Times, after a warm-up call (numba compilation excluded):

- ``ls_functions`` on 1e6 points (c~ log-uniform in [1e-3, 1e4]);
- ``estimate_cor`` on 1e6 wrenches: a mix of wrenches inside the limit surface
  (table inversion of σ (14)), outside it (viscous branch of (13), bracketed
  Newton) and degenerate ones (τ = 0, f_t = 0), and each kind alone;
- ``quasi_static_grasp_force`` on 1e4 loads.

Prints the time, the time per sample, the ratio to the 1 s target and the cost
per sample in units of one ``ls_functions`` evaluation.

Run: ``python benchmarks/bench_contact.py [--n 1000000]``
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from slipsim.blocks.paper import contact as C


def _best(fn, repeat: int = 3) -> float:
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _wrenches(c: C.ContactParams, n: int, kind: str, rng: np.random.Generator):
    ct = 10 ** rng.uniform(-2, 2, n)
    fn = 10 ** rng.uniform(-0.7, 1.3, n)
    s = rng.choice([-1.0, 1.0], n)
    f, t = C.ls_functions(ct, zeta=c.zeta)
    if kind == "inside":
        lam = rng.uniform(0.2, 0.99, n)
        return s * f * C.max_tangential_force(lam * fn, c), -t * C.max_torque(lam * fn, c), fn
    if kind == "outside":
        v = 10 ** rng.uniform(-3, 0, n)
        ft = s * (f + v * ct) * C.max_tangential_force(fn, c)
        tau = -(t + v / (2 * c.zeta)) * C.max_torque(fn, c)
        return ft, tau, fn
    ft = s * rng.uniform(0.1, 5.0, n)
    tau = np.zeros(n)
    half = n // 2
    ft[:half], tau[:half] = 0.0, rng.uniform(-1e-2, 1e-2, half)
    return ft, tau, fn


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000, help="samples per timing (default 1e6)")
    args = ap.parse_args(argv)
    n = args.n
    rng = np.random.default_rng(0)
    c = C.contact_params("aluminum_can")

    t0 = time.perf_counter()
    C.pack(c)
    C.estimate_cor(1.0, 1e-3, 1.0, c)
    C.quasi_static_grasp_force(1.0, 1e-3, c)
    print(f"first use (table build + numba load/compile): {time.perf_counter() - t0:.3f} s")

    ct = 10 ** rng.uniform(-3, 4, n)
    C.ls_functions(ct[:10])
    t_ls = _best(lambda: C.ls_functions(ct))
    rows = [("ls_functions", n, t_ls)]

    parts = {k: _wrenches(c, n, k, rng) for k in ("inside", "outside", "degenerate")}
    mix_idx = rng.permutation(n)
    mix = [np.concatenate([parts[k][j][: n // 3 + 1] for k in parts])[:n][mix_idx] for j in range(3)]
    for name, (ft, tau, fn) in [("estimate_cor (mix 1/3 each)", mix)] + [
        (f"estimate_cor ({k})", v) for k, v in parts.items()
    ]:
        t = _best(lambda: C.estimate_cor(ft, tau, fn, c, c_tilde_max=1.5))
        rows.append((name, n, t))

    m = 10_000
    ftl = rng.uniform(0.1, 10.0, m)
    taul = rng.uniform(0.0, 2e-2, m)
    t = _best(lambda: C.quasi_static_grasp_force(ftl, taul, c, c_tilde_max=1.5))
    rows.append(("quasi_static_grasp_force", m, t))

    # per-sample cost relative to one LS evaluation: steadier than seconds on a
    # shared machine
    ls_ns = 1e9 * t_ls / n
    print(f"{'what':34s} {'samples':>9s} {'time (s)':>9s} {'ns/sample':>10s} {'time/1 s target':>16s} {'x LS eval':>10s}")
    for name, k, t in rows:
        ns = 1e9 * t / k
        print(f"{name:34s} {k:9d} {t:9.4f} {ns:10.1f} {t / 1.0:16.4f} {ns / ls_ns:10.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
