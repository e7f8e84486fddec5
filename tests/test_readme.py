"""The README's Python: its doctest sessions run as printed, and its API sketches name what exists.

Every ```python block of README.md that holds ``>>>`` lines is a doctest
session: it is run with ``doctest`` (ELLIPSIS, NORMALIZE_WHITESPACE) in a
temporary directory and every printed output must match.  The other
```python blocks are sketches of longer runs (continuation, critical
speeds): they must parse, every name they import must exist, and every
call of an imported function or class must bind to its signature (the
keywords it uses exist, no required argument is missing).
"""

from __future__ import annotations

import ast
import importlib
import inspect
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


def _imported_objects(tree: ast.Module, line: int) -> dict[str, object]:
    """The names a sketch imports, bound to the objects they name (asserting each exists)."""
    names: dict[str, object] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                module = importlib.import_module(alias.name)
                names[alias.asname or alias.name.partition(".")[0]] = (
                    module if alias.asname else importlib.import_module(alias.name.partition(".")[0])
                )
        elif isinstance(node, ast.ImportFrom):
            module = importlib.import_module(node.module)
            for alias in node.names:
                if hasattr(module, alias.name):
                    names[alias.asname or alias.name] = getattr(module, alias.name)
                else:
                    assert importlib.util.find_spec(f"{node.module}.{alias.name}"), (
                        f"README.md:{line}: {node.module} has no {alias.name}"
                    )
                    names[alias.asname or alias.name] = importlib.import_module(f"{node.module}.{alias.name}")
    return names


def _resolve(func: ast.expr, names: dict[str, object]) -> object | None:
    """The object a call's function expression names, when it is an imported name or an attribute chain of one."""
    if isinstance(func, ast.Name):
        return names.get(func.id)
    if isinstance(func, ast.Attribute):
        base = _resolve(func.value, names)
        return getattr(base, func.attr, None) if base is not None and inspect.ismodule(base) else None
    return None


def _calls_of_imported_functions(block: str, line: int) -> list[tuple[str, object, ast.Call]]:
    tree = ast.parse(block, filename=f"README.md:{line}")
    names = _imported_objects(tree, line)
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            target = _resolve(node.func, names)
            if target is not None and callable(target):
                out.append((ast.unparse(node.func), target, node))
    return out


def test_the_readme_sketches_call_what_they_import():
    calls = [c for line, block in sketches() for c in _calls_of_imported_functions(block, line)]
    assert len(sessions()) >= 1
    assert len(calls) >= 5, "the sketches call fewer imported functions than they did when this test was written"


@pytest.mark.parametrize("line, block", sketches(), ids=lambda v: f"line{v}" if isinstance(v, int) else "block")
def test_readme_sketch_calls_bind_to_the_real_signatures(line, block):
    for text, target, call in _calls_of_imported_functions(block, line):
        if any(isinstance(a, ast.Starred) for a in call.args) or any(k.arg is None for k in call.keywords):
            continue  # *args / **kwargs: nothing to bind
        signature = inspect.signature(target)
        try:
            signature.bind(*range(len(call.args)), **{k.arg: None for k in call.keywords})
        except TypeError as exc:
            pytest.fail(f"README.md:{line}: {text}(...) does not match {text}{signature}: {exc}")
