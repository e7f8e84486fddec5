"""The README's Python: its doctest sessions run as printed, and its API sketches name what exists.

Every ```python block of README.md that holds ``>>>`` lines is a doctest
session: it is run with ``doctest`` (ELLIPSIS, NORMALIZE_WHITESPACE) in a
temporary directory and every printed output must match.  The other
```python blocks are sketches of longer runs (continuation, critical
speeds): they must parse, and every name they import must exist.
"""

from __future__ import annotations

import ast
import doctest
import importlib
import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCK = re.compile(r"^```python\n(.*?)^```", re.MULTILINE | re.DOTALL)


def python_blocks() -> list[tuple[int, str]]:
    """(line number, text) of every ```python block of the README."""
    text = README.read_text(encoding="utf-8")
    return [(text[: m.start()].count("\n") + 1, m.group(1)) for m in BLOCK.finditer(text)]


def sessions() -> list[tuple[int, str]]:
    return [(line, b) for line, b in python_blocks() if ">>>" in b]


def sketches() -> list[tuple[int, str]]:
    return [(line, b) for line, b in python_blocks() if ">>>" not in b]


def test_the_readme_has_a_session_and_sketches():
    assert len(sessions()) >= 1 and len(sketches()) >= 2


@pytest.mark.parametrize("line, block", sessions(), ids=lambda v: f"line{v}" if isinstance(v, int) else "block")
def test_readme_session_runs_as_printed(line, block, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the session writes run.nc
    parser = doctest.DocTestParser()
    test = parser.get_doctest(block, {}, f"README.md:{line}", str(README), line)
    flags = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
    runner = doctest.DocTestRunner(optionflags=flags)
    report: list[str] = []
    result = runner.run(test, out=report.append)
    assert result.attempted >= 5
    assert result.failed == 0, "".join(report)
    if "save(" in block:
        assert (tmp_path / "run.nc").stat().st_size > 0


@pytest.mark.parametrize("line, block", sketches(), ids=lambda v: f"line{v}" if isinstance(v, int) else "block")
def test_readme_sketch_parses_and_its_imports_exist(line, block):
    tree = ast.parse(block, filename=f"README.md:{line}")
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                importlib.import_module(alias.name)
        elif isinstance(node, ast.ImportFrom):
            module = importlib.import_module(node.module)
            for alias in node.names:
                assert hasattr(module, alias.name) or importlib.util.find_spec(f"{node.module}.{alias.name}"), (
                    f"README.md:{line}: {node.module} has no {alias.name}"
                )
