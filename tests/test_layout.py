"""The folder layout is the architecture: imports flow blocks <- diagrams <- analysis <- cli,
and the generic framework never imports the paper's model (checked on the source, every
import statement, including those inside functions)."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# folder -> the slipsim packages its modules may not import
GENERIC = ("slipsim.blocks.paper", "slipsim.analysis.paper")
RULES = {
    "blocks": ("slipsim.diagrams", "slipsim.analysis", "slipsim.cli"),
    "blocks/library": ("slipsim.diagrams", "slipsim.analysis", "slipsim.cli") + GENERIC,
    "blocks/paper": ("slipsim.diagrams", "slipsim.analysis", "slipsim.cli"),
    "diagrams": ("slipsim.analysis", "slipsim.cli") + GENERIC,
    "analysis/linear": ("slipsim.cli",) + GENERIC,
    "analysis/paper": ("slipsim.cli",),
    "analysis/studies": ("slipsim.cli",) + GENERIC,
}
GENERIC_CORE = ("blocks/core.py", "blocks/declare.py", "blocks/roles.py", "blocks/_build.py", "blocks/units.py",
                "blocks/rates.py", "blocks/_numba_cache.py", "blocks/_cache_clean.py")


def _imports(path: Path) -> list[tuple[int, str]]:
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out += [(node.lineno, node.module)] + [(node.lineno, f"{node.module}.{a.name}") for a in node.names]
    return out


def _violations(folder: str, banned: tuple[str, ...], files=None, root: Path = ROOT) -> list[str]:
    paths = [root / f for f in files] if files else sorted((root / folder).glob("*.py"))
    return [f"{p.relative_to(root)}:{line}: imports {name}" for p in paths for line, name in _imports(p)
            if any(name == b or name.startswith(b + ".") for b in banned)]


@pytest.mark.parametrize("folder", sorted(RULES))
def test_imports_flow_one_way(folder):
    assert _violations(folder, RULES[folder]) == []


def test_json_helper_is_below_everything():
    """slipsim/jsonio.py is used by every layer, so it imports none of them."""
    banned = ("slipsim.blocks", "slipsim.diagrams", "slipsim.analysis", "slipsim.cli")
    assert _violations("slipsim", banned, ["slipsim/jsonio.py", "slipsim/_atomic.py"]) == []


def test_block_contract_knows_no_paper_block():
    assert _violations("blocks", GENERIC, GENERIC_CORE) == []


def test_the_check_sees_a_violation(tmp_path):
    bad = tmp_path / "blocks" / "library"
    bad.mkdir(parents=True)
    (bad / "x.py").write_text("def f():\n    from slipsim.blocks.paper.contact import nb_g\n")
    assert _violations("blocks/library", RULES["blocks/library"], root=tmp_path) == [
        "blocks/library/x.py:2: imports slipsim.blocks.paper.contact",
        "blocks/library/x.py:2: imports slipsim.blocks.paper.contact.nb_g",
    ]
