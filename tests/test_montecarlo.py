"""Monte-Carlo studies: distributions, metrics, checks before any run, Parquet,
resume, local processes vs Dask bit for bit, the command line."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings, strategies as st

from slipsim import diagrams
from slipsim.analysis.paper.robustness_metrics import default_criteria, default_metrics
from slipsim.analysis.studies.distributions import parse_vary
from slipsim.analysis.studies.metrics import Summariser, parse_criterion, parse_metric
from slipsim.analysis.studies.montecarlo import prepare, run_seed, wilson
from slipsim.cli import main
from slipsim.diagrams.batch import LocalExecutor, SerialExecutor

# --------------------------------------------------------------------------- distributions

finite = st.floats(-1e3, 1e3, allow_nan=False)
scale = st.floats(1e-3, 1e2)


@settings(max_examples=25, deadline=None)
@given(m=finite, s=scale, seed=st.integers(0, 2**32 - 1))
def test_normal_draws_are_seeded_prefix_stable_and_have_their_moments(m, s, seed):
    d = parse_vary(f"a.b=normal({m!r},{s!r})")
    x = d.draw(4000, seed)
    assert np.array_equal(x, d.draw(4000, seed))
    assert np.array_equal(x[:100], d.draw(100, seed))  # a smaller study is a prefix
    assert abs(x.mean() - m) < 5 * s / math.sqrt(4000) and abs(x.std() / s - 1) < 0.08
    other = parse_vary(f"a.c=normal({m!r},{s!r})").draw(100, seed)
    assert not np.array_equal(other, x[:100])  # each key its own stream


@settings(max_examples=25, deadline=None)
@given(lo=finite, w=scale, seed=st.integers(0, 2**32 - 1))
def test_bounded_distributions_stay_in_their_support(lo, w, seed):
    hi = lo + w
    for text in (f"uniform({lo!r},{hi!r})", f"truncnormal({lo + w / 3!r},{w!r},{lo!r},{hi!r})",
                 f"triangular({lo!r},{lo + w / 4!r},{hi!r})", f"choice({lo!r},{hi!r})"):
        d = parse_vary(f"x.y={text}")
        v = d.draw(500, seed)
        s0, s1 = d.support()
        assert np.all(v >= s0) and np.all(v <= s1), text
        assert np.array_equal(v[:50], d.draw(50, seed)), text
    c = parse_vary(f"x.y=choice({lo!r},{hi!r})").draw(400, seed)
    assert set(np.unique(c)) <= {lo, hi} and 0.35 < np.mean(c == lo) < 0.65


def test_loguniform_and_lognormal_by_hand():
    v = parse_vary("a.b=loguniform(1e-3,1e3)").draw(20000, 1)
    assert np.all((v >= 1e-3) & (v < 1e3)) and abs(np.mean(np.log10(v))) < 0.05
    w = parse_vary("a.b=lognormal(2.0,1.5)").draw(20000, 1)
    assert abs(np.median(w) / 2.0 - 1) < 0.03 and abs(np.std(np.log(w)) / math.log(1.5) - 1) < 0.03


@pytest.mark.parametrize("text, message", [
    ("slider.mu", "expected KEY=DIST(ARGS)"),
    ("slider.mu=gauss(0.7,0.1)", "unknown distribution 'gauss'"),
    ("slider.mu=normal(0.7)", "takes 2 arguments"),
    ("slider.mu=normal(0.7,-1)", "std must be > 0"),
    ("slider.mu=uniform(1,1)", "low must be < high"),
    ("slider.mu=normal(0.7,__import__)", "must be numbers"),
    ("slider.mu=loguniform(0,1)", "low > 0"),
    ("slider.mu=truncnormal(0,1,10,11)", "more than 6 std"),
])
def test_bad_distributions_are_one_line_errors(text, message):
    with pytest.raises(ValueError) as err:
        parse_vary(text)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_wilson_interval_matches_scipy():
    from scipy.stats import binomtest

    for k, n in [(0, 10), (3, 10), (50, 100), (999, 1000), (7, 7)]:
        ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
        lo, hi = wilson(k, n)
        assert lo == pytest.approx(ci.low, abs=2e-4) and hi == pytest.approx(ci.high, abs=2e-4)


def test_run_seeds_are_distinct_and_reproducible():
    s = [run_seed(3, i) for i in range(2000)]
    assert len(set(s)) == 2000 and s == [run_seed(3, i) for i in range(2000)]
    assert all(0 <= x < 2**31 for x in s) and run_seed(4, 0) != s[0]


# --------------------------------------------------------------------------- metrics


def test_metrics_against_hand_calculation():
    t = np.linspace(0.0, 10.0, 1001)
    x = np.where(t < 4.0, t, 4.0 + 0.0 * t) + np.where((t > 6.0) & (t < 6.5), 1.0, 0.0) - 1.0
    sig = {"a.x": x}

    def m(text):
        return parse_metric(text)(t, sig)

    assert m("f=final(a.x)") == 3.0 and m("p=peak(a.x)") == 4.0 and m("n=min(a.x)") == -1.0
    assert m("e=excursion(a.x)") == 5.0 and m("q=maxabs(a.x)") == 4.0
    assert m("s=settle(a.x,0.05)") == pytest.approx(6.49, abs=0.011)  # the pulse ends at 6.5 s
    assert m("fa=frac_above(a.x,3.5)") == pytest.approx(np.mean(x > 3.5))
    assert m("tp=t_peak(a.x)") == pytest.approx(6.01, abs=0.011)
    ramp = {"a.x": 2.0 * t}
    assert parse_metric("u=mean(a.x)")(t, ramp) == pytest.approx(10.0)  # trapezoid of a ramp: exact
    assert parse_metric("s=settle(a.x)")(t, {"a.x": np.ones_like(t)}) == 0.0


@pytest.mark.parametrize("text, message", [
    ("peak(finger.f_n)", "expected NAME=REDUCTION"),
    ("x=median(finger.f_n)", "unknown reduction 'median'"),
    ("x=peak(finger.f_n,2)", "takes no argument"),
    ("x=frac_above(finger.f_n)", "needs a number"),
])
def test_bad_metrics_are_one_line_errors(text, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        parse_metric(text)


def test_bad_criterion():
    with pytest.raises(ValueError, match="expected METRIC>NUMBER"):
        parse_criterion("slip >> 1")
    c = parse_criterion("slip_translation>1e-3")
    assert list(c.holds([0.0, 2e-3])) == [False, True]


# --------------------------------------------------------------------------- studies


@pytest.fixture(scope="module")
def short():
    return diagrams.load("slip_avoidance").replace(duration=1.0)


def _study(d, n=6, seed=5, **kw):
    metrics = default_metrics(d)
    vary = [parse_vary("slider.mu=normal(0.7,0.05)"), parse_vary("pi.k_p=uniform(3,6)")]
    return prepare(d, vary, samples=n, seed=seed, metrics=metrics, criteria=default_criteria(metrics), chunk_size=2, **kw)


class CountingExecutor(SerialExecutor):
    """Serial, counting chunks; ``stop_after``: interrupt like Ctrl-C."""

    def __init__(self, stop_after=None):
        self.chunks, self.stop_after = 0, stop_after

    def map_chunks(self, batch, chunks, reduce):
        for i, recs in super().map_chunks(batch, chunks, reduce):
            if self.stop_after is not None and self.chunks >= self.stop_after:
                raise KeyboardInterrupt
            self.chunks += 1
            yield i, recs


def test_a_study_writes_parquet_and_resumes_after_an_interruption(short, tmp_path):
    st_ = _study(short)
    with pytest.raises(KeyboardInterrupt):
        st_.run(tmp_path, executor=CountingExecutor(stop_after=1), progress=False)
    assert len(list((tmp_path / "parts").glob("part_*.parquet"))) == 1 and not (tmp_path / "runs.parquet").exists()
    ex = CountingExecutor()
    df = _study(short).run(tmp_path, executor=ex, progress=False)
    assert ex.chunks == 2  # only the chunks not written
    table = pd.read_parquet(tmp_path / "runs.parquet")
    assert list(table["index"]) == list(range(6)) and (table["status"] == "ok").all()
    whole = _study(short).run(tmp_path / "again", executor=SerialExecutor(), progress=False)
    num = [c for c in whole.columns if c not in ("run_s", "cpu_s", "error")]
    pd.testing.assert_frame_equal(table[num], whole[num])  # interrupted + resumed = one go
    assert np.array_equal(df["slider.mu"], parse_vary("slider.mu=normal(0.7,0.05)").draw(6, 5))
    assert table["f_n_peak"].between(0.1, 50).all() and (table["slip_translation"] >= 0).all()
    # each row is simulate() of its diagram
    res = diagrams.simulate(st_.diagram_for(3))
    assert table.loc[3, "f_n_final"] == res["finger.f_n"][-1]
    with pytest.raises(ValueError, match="holds a different study"):
        _study(short, seed=6).run(tmp_path, executor=SerialExecutor(), progress=False)
    # a study grows on what is written: 6 -> 9 samples runs the new chunks only,
    # and 5 samples (a partial last chunk) is the first 5 rows
    ex = CountingExecutor()
    grown = _study(short, n=9).run(tmp_path, executor=ex, progress=False)
    assert ex.chunks == 2 and list(grown["index"]) == list(range(9))
    pd.testing.assert_frame_equal(grown[num].head(6), table[num])
    ex = CountingExecutor()
    five = _study(short, n=5).run(tmp_path, executor=ex, progress=False)
    assert ex.chunks == 1
    pd.testing.assert_frame_equal(five[num], table[num].head(5))


@pytest.mark.parametrize("vary, message", [
    ("slider.mu=normal(0.7,0.5)", "draws fall outside the parameter's range"),
    ("slider.mu=uniform(-0.1,0.5)", "support [-0.1, 0.5] is outside"),
    ("slider.nosuch=uniform(0.1,0.5)", "has no parameter 'nosuch'"),
    ("nosuch.mu=uniform(0.1,0.5)", "no block named 'nosuch'"),
    ("load.pulses[0,1]=uniform(-1,1)", "duration must be > 0"),
])
def test_bad_studies_fail_before_any_run(short, vary, message):
    with pytest.raises(ValueError) as err:
        prepare(short, [parse_vary(vary)], samples=50, seed=1, metrics=default_metrics(short))
    assert message in str(err.value) and "\n" not in str(err.value)


def test_metric_on_a_signal_the_diagram_lacks(short):
    with pytest.raises(ValueError, match="no output 'finger.nosuch'"):
        prepare(short, [], samples=2, metrics=[parse_metric("x=peak(finger.nosuch)")])
    with pytest.raises(ValueError, match="no metric named 'y'"):
        prepare(short, [], samples=2, metrics=[parse_metric("x=peak(finger.f_n)")], criteria=[parse_criterion("y>1")])


def test_dask_local_cluster_gives_the_local_numbers(short, tmp_path):
    distributed = pytest.importorskip("distributed")
    from slipsim.diagrams.batch import DaskExecutor

    local = _study(short).run(tmp_path / "local", executor=LocalExecutor(2), progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None, silence_logs=50) as cluster:
        ex = DaskExecutor(cluster.scheduler_address, timeout=30)
        try:
            assert ex.workers == 2
            dask = _study(short).run(tmp_path / "dask", executor=ex, progress=False)
        finally:
            ex.close()
        # the command line on the same cluster
        assert main(["montecarlo", "slip_avoidance", "--samples", "3", "--duration", "1.0", "--seed", "5", "--chunk", "2",
                     "--vary", "slider.mu=normal(0.7,0.05)", "--vary", "pi.k_p=uniform(3,6)", "--no-figures", "--quiet",
                     "--scheduler", cluster.scheduler_address, "-o", str(tmp_path / "cli")]) == 0
    num = [c for c in local.columns if c not in ("run_s", "cpu_s")]
    pd.testing.assert_frame_equal(local[num], dask[num], check_exact=True)
    cli = pd.read_parquet(tmp_path / "cli" / "runs.parquet")
    pd.testing.assert_frame_equal(cli[num], local[num].head(3), check_exact=True)


def test_cli_bad_specifications_are_one_line_before_any_run(tmp_path, capsys):
    base = ["montecarlo", "slip_avoidance", "--samples", "5", "--duration", "0.5", "-o", str(tmp_path / "o")]
    for extra, message in [
        (["--vary", "slider.nosuch=normal(1,0.1)"], "has no parameter 'nosuch'"),
        (["--vary", "slider.mu=uniform(-1,1)"], "outside the parameter's range"),
        (["--vary", "slider.mu=normal(0.7,0.01)", "--scheduler", "tcp://127.0.0.1:9", "--scheduler-timeout", "1"],
         "does not answer"),
        (["--metric", "x=peak(nosuch.y)"], "no output 'nosuch.y'"),
    ]:
        assert main(base + extra) == 2
        err = capsys.readouterr().err.strip()
        assert message in err and "\n" not in err, err
    assert not (tmp_path / "o").exists()


def test_cli_study_writes_table_summary_and_figures(tmp_path, capsys):
    out = tmp_path / "mc"
    args = ["montecarlo", "slip_avoidance", "--samples", "4", "--duration", "1.0", "--vary", "slider.mu=normal(0.7,0.03)",
            "--vary", "load.pulses[0,2]=uniform(0.1,0.5)", "--workers", "1", "--worst", "1", "--chunk", "2", "-o", str(out), "--quiet"]
    assert main(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["runs"] == 4 and summary["worst"][0]["reproduced_exactly"] is True
    this = summary["this_run"]
    assert this["runs"] == 4 and this["runs_per_s"] == pytest.approx(4 / this["wall_s"])
    assert "runs/s" in (out / "summary.md").read_text()
    for f in ("runs.parquet", "distributions.png", "p_fail.png", "summary.md"):
        assert (out / f).stat().st_size > 0
    df = pd.read_parquet(out / "runs.parquet")
    assert {"slider.mu", "load.pulses[0,2]", "slip_rotation", "slip_translation", "f_n_peak", "f_n_final", "S_mean",
            "settle_f_n", "status", "failed"} <= set(df.columns)
    assert "4 runs" in capsys.readouterr().out


@pytest.mark.slow
def test_lower_plant_friction_never_slips_less(tmp_path):
    """Physics: the controller's model keeps mu = 0.7; a more slippery plant
    slips more (monotone in mu over a sweep, same seeds)."""
    d = diagrams.load("slip_avoidance").replace(duration=8.0)
    metrics = default_metrics(d)
    st_ = prepare(d, [parse_vary("slider.mu=uniform(0.5,0.9)")], samples=24, seed=2, metrics=metrics,
                  criteria=default_criteria(metrics), per_run_seeds=False)
    df = st_.run(tmp_path, executor=LocalExecutor(), progress=False).sort_values("slider.mu")
    ok = df[df["status"] == "ok"]
    lo, hi = ok.head(6)["slip_translation"].median(), ok.tail(6)["slip_translation"].median()
    assert lo > hi
    assert Summariser(st_.metrics).signals == sorted({m.signal for m in metrics})


@pytest.mark.slow
def test_ctrl_c_stops_a_study_at_once_and_the_same_command_resumes(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "int"
    cmd = [sys.executable, "-m", "slipsim", "montecarlo", "slip_avoidance", "--samples", "400", "--duration", "3",
           "--vary", "slider.mu=normal(0.7,0.02)", "--chunk", "5", "--workers", "2", "--no-figures", "-o", str(out)]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.time() + 300
    while not list((out / "parts").glob("part_*.parquet")) and time.time() < deadline:
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    t0 = time.time()
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and time.time() - t0 < 20, err
    assert "resume" in err
    written = len(list((out / "parts").glob("part_*.parquet")))
    assert 0 < written < 80 and not (out / "runs.parquet").exists()
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0 and f"{written * 5} of 400 runs already written" in done.stderr
    assert len(pd.read_parquet(out / "runs.parquet")) == 400


# --------------------------------------------------------------------------- default metrics by roles


def _typed(**roles_by_block):
    """A stand-in diagram: block name -> an object with those roles (what
    default_metrics reads; no block type names involved)."""
    from types import SimpleNamespace

    return SimpleNamespace(block_types={n: SimpleNamespace(roles=r) for n, r in roles_by_block.items()})


def test_default_metrics_follow_roles_not_block_types():
    from slipsim.blocks import roles

    one = _typed(hand={roles.SLIP: {"rotation": "phi", "translation": "dx"}}, jaw={roles.GRASP_FORCE: "squeeze"},
                 other={roles.KINK: True})
    got = {m.name: (m.reduction, m.signal) for m in default_metrics(one)}
    assert got == {"slip_rotation": ("excursion", "hand.phi"), "slip_translation": ("excursion", "hand.dx"),
                   "f_n_peak": ("peak", "jaw.squeeze"), "f_n_final": ("final", "jaw.squeeze"),
                   "settle_f_n": ("settle", "jaw.squeeze")}
    two = _typed(left={roles.SLIP: {"rotation": "a", "translation": "b"}},
                 right={roles.SLIP: {"rotation": "c", "translation": "d"}}, s={roles.SLIP_INDICATOR: "S"})
    ms = default_metrics(two)
    names = [m.name for m in ms]
    assert {"left_slip_rotation", "right_slip_translation", "S_peak", "S_at_limit"} <= set(names)
    assert len(names) == len(set(names))
    crit = {c.text for c in default_criteria(ms)}
    assert crit == {f"{side}_slip_{k}>{v:g}" for side in ("left", "right")
                    for k, v in (("translation", 1e-3), ("rotation", math.radians(1.0)))}
    assert default_metrics(_typed(x={roles.KINK: True})) == []


@pytest.mark.parametrize("plant", ["reduced", "distributed"])
def test_both_plants_get_the_slip_metrics_and_they_match_a_direct_run(short, plant):
    from slipsim.analysis.paper.plant_swap import swap_plant

    d = swap_plant(short.replace(duration=0.3), plant)
    ms = default_metrics(d)
    assert {m.name for m in ms} >= {"slip_rotation", "slip_translation", "f_n_peak", "S_mean"}
    st_ = prepare(d, [parse_vary("slider.mu=uniform(0.6,0.8)")], samples=2, seed=3, metrics=ms,
                  criteria=default_criteria(ms))
    recs = st_.batch.run(st_.cases, reduce=Summariser(st_.metrics), executor=SerialExecutor())
    r = diagrams.simulate(st_.diagram_for(1))
    theta, slip = r.signals["slider.theta"], r.signals["slider.slip"]
    assert recs[1].ok
    assert recs[1].value["slip_rotation"] == float(np.max(np.abs(theta - theta[0])))
    assert recs[1].value["slip_translation"] == float(np.max(np.abs(slip - slip[0])))
