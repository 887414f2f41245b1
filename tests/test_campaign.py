"""Campaign CSV format and loader (analysis.campaign): round trip, units, one-line errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slipsim.analysis.paper.campaign import Campaign, load_campaign, save_campaign

HEADER = "t [s],manoeuvre,f_n [N],f_t [N],tau [N*m],omega [rad/s]"


def _write(tmp_path, text, name="c.csv"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def _good_rows():
    return ["0.000,0,2.0,0.10,0.001,0.0", "0.002,0,2.0,0.20,0.002,0.5", "0.010,1,3.0,0.30,0.003,0.0",
            "0.012,1,3.0,0.40,0.004,-0.1"]


def test_load_good_file_splits_manoeuvres(tmp_path):
    p = _write(tmp_path, "# a free comment\n# truth.mu = 0.47\n" + HEADER + "\n" + "\n".join(_good_rows()) + "\n")
    c = load_campaign(p)
    assert c.n_samples == 4 and c.n_manoeuvres == 2
    np.testing.assert_array_equal(c.starts, [0, 2, 4])
    np.testing.assert_allclose(c.omega, [0.0, 0.5, 0.0, -0.1])
    assert c.truth() == {"mu": 0.47}


def test_columns_any_order_extra_ignored_and_scaled_units(tmp_path):
    head = "omega [deg/s],extra [V],tau [N*mm],f_t [mN],f_n [N],manoeuvre [-],t [ms]"
    rows = ["180,9,2.0,100,2.0,0,0", "90,9,4.0,200,2.0,0,2"]
    c = load_campaign(_write(tmp_path, head + "\n" + "\n".join(rows)))
    np.testing.assert_allclose(c.omega, [math.pi, math.pi / 2])
    np.testing.assert_allclose(c.tau, [2e-3, 4e-3])
    np.testing.assert_allclose(c.f_t, [0.1, 0.2])
    np.testing.assert_allclose(c.t, [0.0, 0.002])


@pytest.mark.parametrize("delim", [",", ";", "\t"])
def test_other_spellings_and_delimiters(tmp_path, delim):
    head = delim.join(["time [s]", "trial", "fn [N]", "ft [N]", "torque [N*m]", "w [rad/s]"])
    rows = [delim.join(r) for r in (("0", "3", "2", "0.1", "0.001", "0"), ("0.002", "3", "2", "0.2", "0.002", "0.5"))]
    c = load_campaign(_write(tmp_path, head + "\n" + "\n".join(rows) + "\n"))
    np.testing.assert_allclose(c.omega, [0.0, 0.5])
    np.testing.assert_allclose(c.tau, [0.001, 0.002])
    assert c.n_manoeuvres == 1 and c.manoeuvre[0] == 3


def test_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    n = 50
    starts = np.array([0, 20, 50])
    man = np.repeat([0, 1], [20, 30])
    t = np.arange(n) * 0.002
    c = Campaign(t=t, manoeuvre=man, f_n=rng.uniform(0.5, 5, n), f_t=rng.normal(size=n),
                 tau=rng.normal(size=n) * 1e-3, omega=rng.normal(size=n), starts=starts,
                 meta={"seed": 3.0, "truth.gamma": 0.254})
    p = tmp_path / "rt.csv"
    save_campaign(c, p, comments=["synthetic"])
    d = load_campaign(p)
    np.testing.assert_array_equal(d.starts, starts)
    np.testing.assert_array_equal(d.manoeuvre, man)
    for k in ("t", "f_n", "f_t", "tau", "omega"):
        np.testing.assert_allclose(getattr(d, k), getattr(c, k), rtol=1e-8, atol=1e-9)
    assert d.meta == {"seed": 3.0, "truth.gamma": 0.254}


def test_subset_keeps_manoeuvres():
    c = Campaign(t=np.arange(6.0), manoeuvre=np.array([0, 0, 1, 1, 1, 2]), f_n=np.ones(6),
                 f_t=np.arange(6.0), tau=np.zeros(6), omega=np.zeros(6), starts=np.array([0, 2, 5, 6]))
    s = c.subset([2, 0])
    np.testing.assert_array_equal(s.f_t, [5.0, 0.0, 1.0])
    np.testing.assert_array_equal(s.starts, [0, 1, 3])
    with pytest.raises(ValueError, match="out of range"):
        c.subset([3])


BAD = {
    "empty": ("", "empty file"),
    "only comments": ("# nothing here\n\n", "empty file"),
    "header only": (HEADER + "\n", "no data rows"),
    "missing column": ("t [s],manoeuvre,f_n [N],f_t [N],tau [N*m]\n0,0,1,0,0\n", "missing column.*omega"),
    "missing unit": ("t [s],manoeuvre,f_n,f_t [N],tau [N*m],omega [rad/s]\n0,0,1,0,0,0\n", "'f_n' has no unit"),
    "wrong unit": ("t [s],manoeuvre,f_n [N],f_t [N],tau [kg],omega [rad/s]\n0,0,1,0,0,0\n",
                   r"'tau' has unit \[kg\], expected \[N\*m\]"),
    "unit on count": ("t [s],manoeuvre [N],f_n [N],f_t [N],tau [N*m],omega [rad/s]\n0,0,1,0,0,0\n",
                      "'manoeuvre' is a count"),
    "duplicate column": ("t [s],t [s],manoeuvre,f_n [N],f_t [N],tau [N*m],omega [rad/s]\n0,0,0,1,0,0,0\n",
                         "'t' appears twice"),
    "non numeric": (HEADER + "\n0,0,1,0,0,0\n0.002,0,1,abc,0,0\n", r":3: column 'f_t' is not a number: 'abc'"),
    "empty cell": (HEADER + "\n0,0,1,,0,0\n", r":2: column 'f_t' is not a number"),
    "short row": (HEADER + "\n0,0,1,0,0\n", r":2: expected 6 cells, got 5"),
    "nan": (HEADER + "\n0,0,1,0,0,0\n0.002,0,1,0,nan,0\n", r":3: column 'tau' is not finite"),
    "inf": (HEADER + "\n0,0,1,0,0,inf\n", r":2: column 'omega' is not finite"),
    "time backwards": (HEADER + "\n0,0,1,0,0,0\n0.004,0,1,0,0,0\n0.002,0,1,0,0,0\n",
                       r":4: time is not strictly increasing within manoeuvre 0"),
    "time repeated": (HEADER + "\n0,0,1,0,0,0\n0,0,1,0,0,0\n", "not strictly increasing"),
    "non contiguous": (HEADER + "\n0,0,1,0,0,0\n1,1,1,0,0,0\n2,0,1,0,0,0\n", r":4: manoeuvre 0 is not contiguous"),
    "fractional id": (HEADER + "\n0,0.5,1,0,0,0\n", "must be an integer id"),
    "negative f_n": (HEADER + "\n0,0,-1,0,0,0\n", "'f_n' must be >= 0"),
    "2-D force": ("t [s],manoeuvre,f_n [N],f_x [N],f_y [N],tau [N*m],omega [rad/s]\n0,0,1,0,0,0,0\n",
                  "no column f_t but f_x, f_y: give the signed tangential force"),
    "names the aliases": ("t [s],manoeuvre,f_n [N],f_t [N],tau [N*m],speed [rad/s]\n0,0,1,0,0,0\n",
                          "also accepted: omega: w, omega_z"),
    "space delimited": ("t_[s] manoeuvre f_n_[N]\n0 0 1\n", "delimiter must be a comma, semicolon or tab"),
    "decimal comma": ("t [s];manoeuvre;f_n [N];f_t [N];tau [N*m];omega [rad/s]\n0;0;1;0,5;0;0\n",
                      "the decimal mark must be a point"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_files_give_one_line_errors(tmp_path, case):
    text, pattern = BAD[case]
    p = _write(tmp_path, text, "bad.csv")
    with pytest.raises(ValueError, match=pattern) as exc:
        load_campaign(p)
    msg = str(exc.value)
    assert "\n" not in msg
    assert "bad.csv" in msg


def test_time_may_restart_between_manoeuvres(tmp_path):
    c = load_campaign(_write(tmp_path, HEADER + "\n0,0,1,0,0,0\n0.002,0,1,0,0,0\n0,1,1,0,0,0\n0.002,1,1,0,0,0\n"))
    assert c.n_manoeuvres == 2


# ---------------------------------------------------------------------------
# Synthetic campaign (the paper's bench simulated with the slider and sensor blocks)
# ---------------------------------------------------------------------------

from slipsim.analysis.paper.campaign import (  # noqa: E402
    KINDS, PARAM_NAMES, SENSOR_RANGE_F_T, SENSOR_RANGE_TAU, design_campaign, parse_kinds, synthetic_campaign,
)

# the paper's ramps at its Table 1 contact, as the unlimited bench (the physics checks below)
RAMPS = dict(kinds="ramp", twist_fraction=0.0, f_n_range=(0.5, 5.0), sensor_range=False)


@pytest.fixture(scope="module")
def pair():
    """The same 12 ramp manoeuvres with and without sensor noise."""
    return synthetic_campaign(12, seed=4, **RAMPS), synthetic_campaign(12, seed=4, noise=False, **RAMPS)


def test_synthetic_layout_and_truth(pair):
    noisy, clean = pair
    assert noisy.n_manoeuvres == 12
    np.testing.assert_array_equal(noisy.starts, clean.starts)
    tr = noisy.truth()
    assert tr["mu"] == 0.47 and tr["beta_a"] == 4.9e9 and tr["gamma"] == 0.254  # Table 1
    assert noisy.meta["J"] == 7.4e-4 and noisy.meta["c_tilde_max"] == 1.5  # slider block defaults
    dt = np.diff(noisy.t)
    np.testing.assert_allclose(dt, 0.002, rtol=1e-9)  # 500 Hz, one campaign clock
    for j in range(12):
        s = slice(noisy.starts[j], noisy.starts[j + 1])
        assert np.ptp(clean.f_n[s]) == 0.0  # constant normal force per manoeuvre
        assert 0.5 <= clean.f_n[s][0] <= 5.0


def test_ground_truth_is_noiseless_and_sensor_noise_has_block_std(pair):
    noisy, clean = pair
    np.testing.assert_array_equal(noisy.omega, clean.omega)  # ground truth without noise
    for name, std in (("f_t", 0.1 / 3), ("tau", 0.002 / 3), ("f_n", 0.1 / 3)):
        e = getattr(noisy, name) - getattr(clean, name)
        assert abs(e.mean()) < 4 * std / math.sqrt(e.size)
        assert e.std() == pytest.approx(std, rel=0.05)


def test_manoeuvres_rest_slide_and_stop(pair):
    _, c = pair
    d = design_campaign(12, 4, kinds="ramp", twist_fraction=0.0, f_n_range=(0.5, 5.0))
    for j in range(12):
        w = c.omega[c.starts[j]:c.starts[j + 1]]
        assert np.all(w[:25] == 0.0)  # at rest before the pre-twist (0.05 s) and the ramp (0.1 s)
        peak = np.abs(w).max()
        # the ramp ends at the load whose steady sliding velocity is the design's peak
        assert peak == pytest.approx(d.omega_peak[j], rel=0.05)
        assert abs(w[-1]) < 0.01 * peak  # released: at rest again
        # sliding at increasing velocity along the ramp (monotone up to the peak, once the
        # pre-twist, which may twist the slider a little at small f_n, has faded)
        k = int(np.argmax(np.abs(w)))
        k0 = int((0.1 + 0.3 * d.t_ramp[j]) / 0.002) + 1  # pre-twist gone at 30 % of the ramp
        assert np.all(np.diff(np.abs(w[k0:k])) > -1e-3 * peak)


def test_sliding_balances_friction_at_peak(pair):
    """Near the end of the ramp the plant slides at the steady state of (1)-(2)."""
    from slipsim.blocks.paper.contact import contact_params, nb_cor, nb_g, nb_radius, nb_sigma1, pack

    _, c = pair
    pc = pack(contact_params())
    for j in range(12):
        s = slice(c.starts[j], c.starts[j + 1])
        k = int(np.argmax(np.abs(c.omega[s])))
        ft, tq, fn, w = c.f_t[s][k], c.tau[s][k], c.f_n[s][k], c.omega[s][k]
        ct = nb_cor(ft, tq, fn, 0.0, 1.5, pc)
        y = tq - ct * nb_radius(fn, pc) * ft  # (20)
        # |y| = g + sigma1 |omega| in steady sliding (z = g/sigma0, zdot = 0)
        assert abs(y) == pytest.approx(nb_g(fn, ct, pc) + nb_sigma1(fn, ct, pc) * abs(w), rel=0.05)


def test_seeds_reproduce_and_differ():
    a = synthetic_campaign(3, seed=11)
    b = synthetic_campaign(3, seed=11)
    c = synthetic_campaign(3, seed=12)
    np.testing.assert_array_equal(a.tau, b.tau)
    assert not np.array_equal(a.tau[: c.tau.size], c.tau[: a.tau.size])


def test_plant_step_converged():
    """The reference bench's ground truth does not depend on its RK4 step bound (h * rate <= hrate)."""
    a = synthetic_campaign(5, seed=3, noise=False, hrate=1.0, bench="rk4", **RAMPS)
    b = synthetic_campaign(5, seed=3, noise=False, hrate=0.25, bench="rk4", **RAMPS)
    e = a.omega - b.omega
    assert np.sqrt(np.mean(e * e)) < 1e-3
    assert np.abs(e).max() < 0.03 * np.abs(b.omega).max()
    # every kind: the breakaway transients (the bristles let go within ms) converge less
    a = synthetic_campaign(6, seed=3, noise=False, hrate=1.0, bench="rk4")
    b = synthetic_campaign(6, seed=3, noise=False, hrate=0.25, bench="rk4")
    e = a.omega - b.omega
    assert np.sqrt(np.mean(e * e)) < 1e-3
    assert np.abs(e).max() < 0.15 * np.abs(b.omega).max()


def test_synthetic_round_trip(tmp_path, pair):
    noisy, _ = pair
    p = tmp_path / "syn.csv"
    save_campaign(noisy, p)
    d = load_campaign(p)
    assert d.truth() == noisy.truth()
    np.testing.assert_allclose(d.omega, noisy.omega, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(d.tau, noisy.tau, rtol=1e-8, atol=1e-15)


def test_design_and_generator_reject_bad_input():
    with pytest.raises(ValueError, match="'manoeuvres'"):
        design_campaign(0)
    with pytest.raises(ValueError, match="'seed'"):
        design_campaign(3, seed=-1)
    with pytest.raises(ValueError, match="'f_n_range'"):
        design_campaign(3, f_n_range=(2.0, 1.0))
    with pytest.raises(ValueError, match="'truth'"):
        synthetic_campaign(2, truth={"nu": 1.0})
    with pytest.raises(ValueError, match="gamma"):
        synthetic_campaign(2, truth={"gamma": 0.4})
    with pytest.raises(ValueError, match="'dt'"):
        synthetic_campaign(2, dt=0.0)


def test_cli_campaign_writes_a_loadable_file(tmp_path):
    from slipsim.cli import main

    out = tmp_path / "c.csv"
    assert main(["campaign", "-o", str(out), "--manoeuvres", "3", "--seed", "2"]) == 0
    c = load_campaign(out)
    assert c.n_manoeuvres == 3 and set(c.truth()) >= set(PARAM_NAMES)
    assert main(["campaign", "-o", str(out), "--manoeuvres", "0"]) == 2  # one-line error, status 2




# ---------------------------------------------------------------------------
# A bench a real sensor could record: its range, the manoeuvres that carry sigma0, sigma_z
# ---------------------------------------------------------------------------

# a contact with Table 2's viscous scale (beta_A 1e7..1e9 rather than Table 1's 4.9e9)
SOFT = dict(mu=0.6, beta_a=3e8, sigma0=8.0, sigma_z=0.3, delta=0.0022, gamma=0.2)


@pytest.fixture(scope="module")
def mixed():
    """Every kind, pure twists included, noiseless, at a Table-2-like contact."""
    return synthetic_campaign(15, seed=6, noise=False, truth=SOFT, kinds="ramp=1,reversal=1,breakaway=1",
                              twist_fraction=0.3)


@pytest.mark.parametrize("truth", [None, SOFT])
def test_loads_stay_in_the_sensor_range(truth):
    """With the range limit the friction wrench stays inside the sensor's range; Table 1's
    beta_A without it needs tens to hundreds of N at the same sliding velocities."""
    lim = synthetic_campaign(8, seed=2, noise=False, truth=truth, kinds="ramp")
    assert lim.meta["max_abs_f_t"] <= SENSOR_RANGE_F_T and lim.meta["max_abs_tau"] <= SENSOR_RANGE_TAU
    assert np.abs(lim.omega).max() > 0.01  # still slides
    if truth is None:
        free = synthetic_campaign(8, seed=2, noise=False, sensor_range=False, kinds="ramp", omega_range=(0.5, 0.8))
        assert free.meta["max_abs_f_t"] > 3 * SENSOR_RANGE_F_T
        assert lim.meta["range_limited"] >= 1


def test_kinds_mix_and_parse():
    d = design_campaign(300, 1, kinds="ramp=0.5,reversal=0.25,breakaway=0.25", twist_fraction=0.2)
    counts = {k: int(np.sum(d.kind == v)) for k, v in KINDS.items()}
    assert 120 < counts["ramp"] < 180 and 50 < counts["reversal"] < 100 and 50 < counts["breakaway"] < 100
    assert 0.12 < np.mean(d.alpha == np.pi / 2) < 0.3
    assert parse_kinds("ramp,reversal") == {"ramp": 0.5, "reversal": 0.5}
    for bad, msg in (("skid=1", "unknown manoeuvre kind"), ("ramp=x", "NAME=FRACTION"), ("ramp=0", "positive sum")):
        with pytest.raises(ValueError, match=msg):
            parse_kinds(bad)


def test_reversals_slide_both_ways_and_breakaway_sticks_first(mixed):
    """Reversals: omega takes both signs twice (two periods) with slow peaks; breakaway: at
    rest (presliding only) through the 90 % preload, then sliding after the step."""
    d = design_campaign(15, 6, kinds="ramp=1,reversal=1,breakaway=1", twist_fraction=0.3)
    assert set(d.kind) == {0, 1, 2}
    for j in range(15):
        w = mixed.omega[mixed.starts[j]:mixed.starts[j + 1]]
        peak = np.abs(w).max()
        if d.kind[j] == KINDS["reversal"]:
            # it slides both ways (the bristles reverse), slowly
            assert w.max() > 0.005 and w.min() < -0.005
            assert peak < 0.5
        elif d.kind[j] == KINDS["breakaway"]:
            assert peak > 0.005
            if d.f_n[j] >= 1.5:  # at small f_n the pre-twist alone exceeds the LS
                # late in the 0.3 s preload (pre-twist gone) only presliding creep, well below
                # the slide after the step
                pre = w[int(0.32 / 0.002):int(0.39 / 0.002)]
                assert np.abs(pre).max() < 0.25 * peak


def test_pure_twists_have_the_cor_at_the_centre(mixed):
    """alpha = 90 deg: pure torque, f_t ~ 0, the CoR estimator puts c~ at 0 while sliding."""
    from slipsim.blocks.paper.contact import contact_params, nb_cor, pack

    d = design_campaign(15, 6, kinds="ramp=1,reversal=1,breakaway=1", twist_fraction=0.3)
    pc = pack(contact_params(**SOFT))
    twists = np.flatnonzero(d.alpha == np.pi / 2)
    assert twists.size >= 2
    for j in twists:
        s = slice(mixed.starts[j], mixed.starts[j + 1])
        k = int(np.argmax(np.abs(mixed.omega[s])))
        ct = nb_cor(mixed.f_t[s][k], mixed.tau[s][k], mixed.f_n[s][k], 0.0, 1.5, pc)
        assert abs(ct) < 0.05


def test_cli_campaign_takes_the_truth(tmp_path):
    from slipsim.cli import main

    tf = tmp_path / "truth.yaml"
    tf.write_text("mu: 0.8\nbeta_a: 2.0e8\ngamma: 0.3\n")
    out = tmp_path / "c.csv"
    assert main(["campaign", "-o", str(out), "--manoeuvres", "2", "--truth", str(tf), "--sigma0", "20",
                 "--kinds", "breakaway=1"]) == 0
    tr = load_campaign(out).truth()
    assert tr["mu"] == 0.8 and tr["beta_a"] == 2e8 and tr["gamma"] == 0.3 and tr["sigma0"] == 20.0
    assert tr["delta"] == 0.0018  # the rest from Table 1
    tf.write_text("nu: 1\n")
    assert main(["campaign", "-o", str(out), "--manoeuvres", "2", "--truth", str(tf)]) == 2
    assert main(["campaign", "-o", str(out), "--manoeuvres", "2", "--kinds", "skid=1"]) == 2


def test_vibrations_stay_in_presliding():
    """A load oscillating inside the LS: omega oscillates at the load's frequency with both signs,
    far slower than a slide (presliding: omega = dz/dt, |z| < g/sigma0)."""
    d = design_campaign(4, 3, kinds="vibration", twist_fraction=0.0, f_n_range=(2.0, 5.0))
    c = synthetic_campaign(4, 3, noise=False, truth=SOFT, design=d)
    for j in range(4):
        w = c.omega[c.starts[j]:c.starts[j + 1]]
        seg = w[int(0.25 / 0.002):int((0.1 + d.t_ramp[j] - 0.15) / 0.002)]
        assert seg.max() > 0 > seg.min()
        crossings = np.sum(np.diff(np.sign(seg)) != 0) / 2
        expect = d.freq_hz[j] * seg.size * 0.002
        assert crossings == pytest.approx(expect, rel=0.3, abs=1.5)
        assert np.abs(w).max() < 0.1  # rad/s: no slide
