"""diagrams.batch: one plan, many parameter sets and seeds, bit-identical to simulate."""

from __future__ import annotations

import zlib

import numpy as np
import pytest

from slipsim import diagrams
from slipsim.diagrams.batch import Batch, Case, LocalExecutor, SerialExecutor, parse_key


@pytest.fixture(scope="module")
def noisy():
    # the shipped slip-avoidance loop: sensor noise on (seeded by the diagram)
    return diagrams.load("slip_avoidance").replace(duration=1.5)


@pytest.fixture(scope="module")
def noiseless():
    return diagrams.load("exp4_can_full").replace(duration=1.5)


def _reference(d, params, seed):
    """The same run the slow way: a rebuilt diagram and simulate()."""
    plain = {k: v for k, v in params.items() if "[" not in k}
    for k, v in params.items():
        if "[" in k:
            blk, pname, idx = parse_key(k)
            name = f"{blk}.{pname}"
            tab = np.array(plain.get(name, d.blocks[blk].param_values[pname]), dtype=float)
            tab[idx] = v
            plain[name] = tab.tolist()
    dd = d.with_params(plain) if plain else d
    if seed is not None:
        dd = dd.replace(seed=seed)
    return diagrams.simulate(dd)


def _cases(rng, n):
    """Generated cases: plant friction, controller gain, load mass, a pulse
    entry, seeds of both kinds (kept / replaced)."""
    out = []
    for i in range(n):
        p = {"slider.mu": float(rng.uniform(0.55, 0.9))}
        if rng.random() < 0.6:
            p["pi.k_p"] = float(rng.uniform(2.0, 8.0))
        if rng.random() < 0.5:
            p["load.mass"] = float(rng.uniform(0.1, 0.4))
        if rng.random() < 0.5:
            p["load.pulses[0,2]"] = float(rng.uniform(-0.5, 0.5))
        seed = None if rng.random() < 0.3 else int(rng.integers(0, 2**31))
        out.append(Case(i, p, seed))
    return out


def test_batch_runs_equal_simulate_bit_for_bit(noisy):
    b = Batch(noisy)
    for case in _cases(np.random.default_rng(17), 4):
        rec = b.run_case(case)
        assert rec.ok, rec.error
        ref = _reference(noisy, case.params, case.seed)
        for name in ref.signals:
            assert np.array_equal(ref[name], rec.value[name]), (case, name)
        assert np.array_equal(b.t, ref.t)


def test_the_diagram_of_a_case_reruns_it_exactly(noisy):
    b = Batch(noisy, log=["finger.f_n"])
    case = Case(0, {"slider.mu": 0.61, "load.pulses[0,0]": 1.2}, 99)
    rec = b.run_case(case)
    res = diagrams.simulate(b.diagram_for(case))
    assert np.array_equal(res["finger.f_n"], rec.value["finger.f_n"])
    assert set(res.signals) == set(noisy.log)  # the full traces of the given diagram


def test_seeds_change_the_noise_only_when_there_is_noise(noisy, noiseless):
    b = Batch(noisy, log=["sensor.f_t_m"])
    a, a2, c = (b.run_case(Case(0, {}, s)).value["sensor.f_t_m"] for s in (5, 5, 6))
    assert np.array_equal(a, a2) and not np.array_equal(a, c)
    same = Batch(noisy, log=["sensor.f_t_m"]).run_case(Case(0, {}, noisy.seed)).value["sensor.f_t_m"]
    kept = b.run_case(Case(0, {}, None)).value["sensor.f_t_m"]
    assert np.array_equal(same, kept)  # seed None keeps the diagram's seed
    q = Batch(noiseless, log=["finger.f_n"])
    assert np.array_equal(q.run_case(Case(0, {}, 1)).value["finger.f_n"], q.run_case(Case(0, {}, 2)).value["finger.f_n"])


def test_vectors_touch_only_the_changed_block(noisy):
    b = Batch(noisy)
    P, X0 = b.vectors({"pi.k_p": 7.5})
    B = b.plan.B[b.plan.names.index("pi")]
    changed = np.nonzero(P != b.plan.P)[0]
    assert changed.size >= 1 and np.all((changed >= B[6]) & (changed < B[6] + B[7]))
    assert np.array_equal(X0, b.plan.X0)
    P0, _ = b.vectors({})
    assert np.array_equal(P0, b.plan.P)


@pytest.mark.parametrize("params, message", [
    ({"nosuch.mu": 0.5}, "no block named 'nosuch'"),
    ({"slider.nosuch": 0.5}, "has no parameter 'nosuch'"),
    ({"slider.mu": -0.1}, "outside its range"),
    ({"slider.mu[0,1]": 0.5}, "is not a table"),
    ({"load.pulses": 1.0}, "is a table"),
    ({"load.pulses[7,0]": 1.0}, "no entry [7,0]"),
    ({"load.pulses[0,1]": -1.0}, "duration must be > 0"),
    ({"slider mu": 1.0}, "expected 'block.param'"),
])
def test_bad_cases_are_one_line_errors(noisy, params, message):
    b = Batch(noisy)
    with pytest.raises(ValueError) as err:
        b.vectors(params)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_a_stopped_run_is_a_record_not_an_exception():
    text = """\
duration: 0.5
blocks:
  src: {type: step, params: {t_step: 0.2, final: 1.0}}
  g: {type: lag, params: {tau: 0.05}}
connections:
  - src.y -> g.u
"""
    d = diagrams.load(text)
    b = Batch(d)
    good, bad = b.run([Case(0, {"src.final": 2.0}), Case(1, {"src.final": 1e308}), ], executor=SerialExecutor())
    assert good.ok and good.value["g.y"][-1] == pytest.approx(2.0 * (1 - np.exp(-0.3 / 0.05)), rel=1e-5)
    with pytest.raises(diagrams.SimulationError) as ref:
        diagrams.simulate(d.with_params({"src.final": 1e308}))
    assert not bad.ok and bad.value is None and bad.error == " ".join(str(ref.value).split())
    assert bad.t_stop == pytest.approx(ref.value.t)


def _peak(t, signals, case):
    return float(np.max(signals["finger.f_n"]))


def test_local_processes_give_the_serial_numbers(noisy):
    b = Batch(noisy, log=["finger.f_n"])
    cases = _cases(np.random.default_rng(3), 6)
    ser = b.run(cases, reduce=_peak, executor=SerialExecutor())
    loc = b.run(cases, reduce=_peak, executor=LocalExecutor(2), chunk_size=2)
    assert [r.index for r in loc] == list(range(6))
    assert [r.value for r in ser] == [r.value for r in loc]
    with pytest.raises(ValueError, match="at least 1"):
        LocalExecutor(0)


@pytest.mark.slow
@pytest.mark.parametrize("name", diagrams.list_shipped())
def test_every_shipped_diagram_batches_bit_identically(name):
    d = diagrams.load(name).replace(duration=4.0)
    b = Batch(d)
    # crc32, not hash(): str hashes change per process, and so would the cases
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    keys = [f"{n}.{p.name}" for n, blk in d.blocks.items() for p in d.block_types[n].params
            if p.kind == "float" and isinstance(blk.param_values.get(p.name), float) and blk.param_values[p.name] > 0]
    compared = 0
    for i in range(12):  # about a quarter of the keys are refused (shared or bounded): draw until 3 compare
        if compared == 3:
            break
        key = keys[int(rng.integers(len(keys)))]
        value = b.plan.blocks[key.split(".")[0]].param_values[key.split(".")[1]] * float(rng.uniform(0.9, 1.1))
        case = Case(i, {key: value}, int(rng.integers(0, 1000)))
        try:
            ref = _reference(d, case.params, case.seed)
        except (ValueError, diagrams.SimulationError):
            continue  # a factory's cross-check or a stopped run: covered elsewhere
        rec = b.run_case(case)
        assert rec.ok
        for s in ref.signals:
            assert np.array_equal(ref[s], rec.value[s]), (name, key, s)
        compared += 1
    assert compared == 3, name


def test_continuous_idealisation_batches_like_simulate(noisy):
    d = noisy.replace(duration=0.5)
    b = Batch(d, log=["finger.f_n", "indicator.S"], continuous=True)
    rec = b.run_case(Case(0, {"pi.k_p": 5.0, "slider.mu": 0.65}, 4))
    ref = diagrams.simulate(d.with_params({"pi.k_p": 5.0, "slider.mu": 0.65}).replace(seed=4), continuous=True)
    assert rec.ok and np.array_equal(ref["finger.f_n"], rec.value["finger.f_n"])
    assert np.array_equal(ref["indicator.S"], rec.value["indicator.S"])
