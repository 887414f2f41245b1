"""The README's Python analysis example runs as written (a doctest of the docs)."""

import re
import warnings
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def _analysis_block() -> str:
    text = README.read_text()
    sec = text.split("## Linear analysis in Python", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", sec, flags=re.S)
    assert len(blocks) == 1, "the analysis section has one python example"
    return blocks[0]


def test_readme_analysis_example_runs(capsys):
    code = _analysis_block()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        exec(compile(code, str(README) + ":analysis-example", "exec"), {"__name__": "readme_example"})
    out = capsys.readouterr().out
    assert re.search(r"GM [\d.]+ dB at [\d.]+ rad/s, PM [\d.]+ deg at [\d.]+ rad/s", out)
