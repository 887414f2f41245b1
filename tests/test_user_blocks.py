"""User block types: a module next to a diagram (YAML ``imports:``), an entry point."""

from __future__ import annotations

import sys
import uuid

import numpy as np
import pytest

from slipsim import cli, diagrams
from slipsim.blocks import core

MODULE = '''
"""A user's block: y = gain * u, declared once."""
from numba import njit

from slipsim.blocks._build import build_block, params
from slipsim.blocks.core import Param, Signal
from slipsim.blocks.declare import declare


@njit(cache=False)
def _out(t, x, u, p, y):
    y[0] = p[0] * u[0]


def scaled(*, name=None, dt=0.0, **given):
    """y = gain u (direct feedthrough)."""
    v = params(SCALED, given)
    return build_block(SCALED, name=name, dt=dt, p=SCALED.pack(gain=v["gain"]), x0=[], output=_out,
                       step=None, feedthrough={"y": ("u",)}, param_values=v)


SCALED = declare("{name}", factory=scaled, summary="y = gain u", inputs=(Signal("u", "="),),
                 outputs=(Signal("y", "="),), params=(Param("gain", 1.0, "1", "gain"),),
                 layout=("gain",), feedthrough=("y",))
'''

DIAGRAM = """\
imports: [{module}]
duration: 0.5
base_step: 0.01
blocks:
  src: {{type: step, params: {{t_step: 0.1, final: 2.0}}}}
  gain: {{type: {name}, params: {{gain: {gain}}}}}
  lag: {{type: lag, params: {{tau: 0.05}}}}
connections:
  - src.y -> gain.u
  - gain.y -> lag.u
"""


@pytest.fixture
def user_module(tmp_path, request):
    tag = uuid.uuid4().hex[:8]
    name, mod = f"user_scaled_{tag}", f"my_blocks_{tag}"
    (tmp_path / f"{mod}.py").write_text(MODULE.replace("{name}", name))
    yield tmp_path, mod, name
    core._REGISTRY.pop(name, None)
    sys.modules.pop(mod, None)


def test_block_in_a_separate_file_validates_through_the_cli(user_module, capsys):
    tmp, mod, name = user_module
    f = tmp / "d.yaml"
    f.write_text(DIAGRAM.format(module=mod, name=name, gain=2.5))
    assert cli.main(["validate", str(f)]) == 0
    assert f"gain: {name}" in capsys.readouterr().out or name in diagrams.load(f).block_types["gain"].name
    assert diagrams.load(f).signal_unit("gain.y") == "1"  # '=' with nothing fixing it


@pytest.mark.slow  # compiles the loop with a new kernel (~35 s)
@pytest.mark.parametrize("gain", [0.5, -3.0])
def test_block_in_a_separate_file_runs_through_slipsim_run(user_module, gain, capsys):
    tmp, mod, name = user_module
    f = tmp / "d.yaml"
    f.write_text(DIAGRAM.format(module=mod, name=name, gain=gain))
    assert mod not in sys.modules
    out = tmp / "out"
    assert cli.main(["run", str(f), "-o", str(out)]) == 0
    data = np.load(out / "signals.npz") if (out / "signals.npz").exists() else None
    d = diagrams.load(f)
    r = diagrams.simulate(d)
    # y = gain * 2 after the step, through a 50 ms lag: at 0.5 s, 0.4 s after the step
    assert r["gain.y"][-1] == pytest.approx(2.0 * gain)
    assert r["lag.y"][-1] == pytest.approx(2.0 * gain * (1 - np.exp(-0.4 / 0.05)), rel=1e-4)
    assert data is None or "gain.y" in data
    assert "imports" in d.to_dict() and diagrams.load(d.to_yaml(), name="x").to_dict()["imports"] == [mod]


def test_import_errors_point_at_the_imports_line(tmp_path):
    f = tmp_path / "d.yaml"
    f.write_text("duration: 1\nimports:\n  - no_such_module_xyz\nblocks: {a: {type: constant}}\n")
    with pytest.raises(diagrams.DiagramError) as e:
        diagrams.load(f)
    assert e.value.line == 3 and "no_such_module_xyz" in str(e.value) and "ModuleNotFoundError" in str(e.value)
    (tmp_path / "broken_mod_q.py").write_text("raise RuntimeError('boom')\n")
    f.write_text("duration: 1\nimports: [broken_mod_q]\nblocks: {a: {type: constant}}\n")
    with pytest.raises(diagrams.DiagramError, match=r"d.yaml:2: imports\[0\]: cannot import 'broken_mod_q': RuntimeError: boom"):
        diagrams.load(f)
    f.write_text("duration: 1\nimports: [os; rm]\nblocks: {a: {type: constant}}\n")
    with pytest.raises(diagrams.DiagramError, match="module name"):
        diagrams.load(f)


def test_entry_point_group_registers_types(tmp_path, monkeypatch):
    name = "user_ep_scaled"
    mod = "slipsim_test_plugin_mod"
    (tmp_path / f"{mod}.py").write_text(MODULE.replace("{name}", name))
    dist = tmp_path / "slipsim_test_plugin-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: slipsim-test-plugin\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(f"[slipsim.blocks]\nscaled = {mod}\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(core, "_PLUGINS_LOADED", False)
    try:
        reg = core.registry()
        assert name in reg and reg[name].factory(gain=2.0).kernel.p[0] == 2.0
    finally:
        core._REGISTRY.pop(name, None)
        sys.modules.pop(mod, None)


def test_broken_plugin_warns_and_keeps_the_shipped_blocks(tmp_path, monkeypatch):
    dist = tmp_path / "slipsim_broken-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: slipsim-broken\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[slipsim.blocks]\nbroken = no_such_plugin_module_q\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(core, "_PLUGINS_LOADED", False)
    with pytest.warns(RuntimeWarning, match="plug-in 'broken'"):
        reg = core.registry()
    assert "slider" in reg
