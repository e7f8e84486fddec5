"""Hostile specs and expressions: each is accepted, or refused with one line, quickly.

Property tests (Hypothesis) over mutations of the shipped specs — a field
replaced by a random TOML value of any type, a string by a hostile one
(format fields, braces, huge numbers, deep parentheses, unicode), a field
deleted or added, the text corrupted — and over random expression text for
:func:`modelgen.expr.parse_expression` and :func:`modelgen.build_ode`
(strings and SymPy expressions; the C code of what is accepted is
generated, but not compiled).  The property: the input loads (derives,
builds), or a ``SpecError`` / ``ExpressionError`` (both ``ValueError``) with a
one-line message is raised, within a few seconds.  The command line gives
one line on stderr and a non-zero status.
"""

from __future__ import annotations

import copy
import math
import signal
import tomllib
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import date, datetime, time
from pathlib import Path
from typing import Any

import pytest
import sympy as sp
from conftest import SPECS
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import modelgen.ode
from modelgen.ccode import CModule
from modelgen.cli import main
from modelgen.derive import derive
from modelgen.expr import ExpressionError, parse_expression
from modelgen.spec import SpecError, SpecWarning, load_spec
from modelgen.system import jacobian_chain

PAPER = SPECS / "paper.toml"
SMALL = SPECS / "single_wheelset.toml"
#: Seconds any single example may take before it counts as a hang.
HANG = 20.0

SETTINGS = {
    "deadline": None,
    "database": None,
    # the fixtures (a directory, capsys, a monkeypatched compiler) are meant to be shared by all examples
    "suppress_health_check": [HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.function_scoped_fixture],
}


class TookTooLong(BaseException):
    """Raised by the alarm of :func:`_deadline` (a BaseException: nothing under test catches it)."""


@contextmanager
def _deadline(seconds: float = HANG) -> Iterator[None]:
    """Fail, instead of hanging, when the block takes longer than `seconds`."""

    def alarm(signum: int, frame: object) -> None:
        raise TookTooLong(f"took more than {seconds} s")

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _one_line(error: BaseException) -> str:
    message = str(error)
    assert message, repr(error)
    assert "\n" not in message and "\r" not in message, message
    assert "Traceback" not in message
    return message


# ---------------------------------------------------------------------------
# A small TOML writer, so that mutations are made on data, not on text
# ---------------------------------------------------------------------------


def _toml_string(text: str) -> str:
    out = []
    for char in text:
        if char in '"\\':
            out.append("\\" + char)
        elif ord(char) < 0x20 or ord(char) == 0x7F:
            out.append(f"\\u{ord(char):04x}")
        else:
            out.append(char)
    return '"' + "".join(out) + '"'


def _toml(value: Any) -> str:
    """One TOML value, inline."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, datetime | date | time):
        return value.isoformat()
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_toml_string(str(k))} = {_toml(v)}" for k, v in value.items()) + " }"
    raise TypeError(type(value))


def _dump(data: dict[str, Any]) -> str:
    """A TOML document: tables as ``[name]``, arrays of tables as ``[[name]]``, the rest inline."""
    head, body = [], []
    for key, value in data.items():
        name = _toml_string(key)
        if isinstance(value, dict):
            body.append(f"[{name}]")
            body.extend(f"{_toml_string(str(k))} = {_toml(v)}" for k, v in value.items())
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            for item in value:
                body.append(f"[[{name}]]")
                body.extend(f"{_toml_string(str(k))} = {_toml(v)}" for k, v in item.items())
        else:
            head.append(f"{name} = {_toml(value)}")
    return "\n".join(head + body) + "\n"


def _paths(value: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path (tuple of keys and indices) into `value`, the root excluded."""
    out = []
    items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
    for key, child in items:
        out.append((*prefix, key))
        out.extend(_paths(child, (*prefix, key)))
    return out


def _get(data: Any, path: tuple) -> Any:
    for key in path:
        data = data[key]
    return data


PAPER_DATA = tomllib.loads(PAPER.read_text())
SMALL_DATA = tomllib.loads(SMALL.read_text())
PAPER_PATHS = _paths(PAPER_DATA)
SMALL_PATHS = _paths(SMALL_DATA)
SMALL_STRINGS = [p for p in SMALL_PATHS if isinstance(_get(SMALL_DATA, p), str)]
PAPER_STRINGS = [p for p in PAPER_PATHS if isinstance(_get(PAPER_DATA, p), str)]

HOSTILE_STRINGS = [
    "{pm.foo}",
    "{0}",
    "{}",
    "-I_wy*{",
    "}",
    "{{i}}",
    "{side.__class__.__name__}",
    "{side!r}",
    "{i:>1000000}",
    "{pm[0]}",
    "F_{i}{side}{i}{side}",
    "w{i}\n",
    "x" * 300,
    "__import__('os').system('true')",
    "(K_y^10000)^10000",
    "(K_px^64)^64",
    "1e999999999*K_y",
    "1e-999999999",
    "9" * 400,
    "exp(exp(exp(10.0)))",
    "exp(1000)*K_px",
    "*".join(["K_px"] * 3000),
    "+".join(["1"] * 5001),
    "(" * 200 + "M_w" + ")" * 200,
    "(d_w + W + K_x + K_y + V + mu)^24",
    "(a_0 + r_0 + d_w + M_w + I_wy + V + g + E)^64",
    "*".join(f"sin({k}*y_w)" for k in range(1, 300)),
    "2^100*y_w",
    "123456789012345678901234567890",
    "sqrt(-M_w)",
    "M_w*t",
    "-M_w",
    "0",
    "nan",
    "inf",
    "α_β",
    "\u202e",
    "t",
    "pi",
    "sin",
    "E",
    "I",
    "zoo",
    "y_w1",
    "dpsi_w",
    "L\x00",
]

toml_leaves = st.one_of(
    st.booleans(),
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=30),
    st.sampled_from(HOSTILE_STRINGS),
    st.dates(),
    st.times(),
)
toml_values = st.recursive(
    toml_leaves,
    lambda children: st.one_of(
        st.lists(children, max_size=4),
        st.dictionaries(st.sampled_from(["x", "y", "z", "i", "body", "at", "value", "k", "\n"]), children, max_size=3),
    ),
    max_leaves=8,
)
hostile_text = st.one_of(
    st.sampled_from(HOSTILE_STRINGS),
    st.text(alphabet="{}()[].:!0123456789eEabcixyz_ *^+-/\n", max_size=40),
    st.text(max_size=40),
    st.builds(lambda n: "(" * n + "K_y" + ")" * n, st.integers(0, 300)),
    st.builds(lambda n, e: f"K_y^{n}" if e else f"1e{n}", st.integers(-(10**12), 10**12), st.booleans()),
)


@st.composite
def mutants(draw: st.DrawFn, data: dict[str, Any], paths: list[tuple], strings: list[tuple]) -> dict[str, Any]:
    """`data` with one to three random mutations."""
    out = copy.deepcopy(data)
    for _ in range(draw(st.integers(1, 3))):
        how = draw(st.sampled_from(["replace", "string", "delete", "add"]))
        path = draw(st.sampled_from(strings if how == "string" else paths))
        try:
            parent = _get(out, path[:-1])
            old = parent[path[-1]]
        except (KeyError, IndexError, TypeError):
            continue  # an earlier mutation removed or replaced this part
        if how == "replace":
            parent[path[-1]] = draw(toml_values)
        elif how == "string" and isinstance(old, str):
            parent[path[-1]] = draw(hostile_text)
        elif how == "delete":
            del parent[path[-1]]
        elif how == "add" and isinstance(old, dict):
            old[draw(st.sampled_from(["over", "signed", "runtime", "bearing", "extra", "mass", "x"]))] = draw(
                toml_values
            )
    return out


@pytest.fixture(scope="module")
def work(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("hostile")


def _write(work: Path, data: dict[str, Any], name: str) -> Path:
    path = work / name
    path.write_text(_dump(data), encoding="utf-8")
    return path


def _load_or_refuse(path: Path, *, derived: bool) -> str | None:
    """Load (and derive) `path`; the error message if refused, ``None`` if accepted (and then sound)."""
    with warnings.catch_warnings(record=True) as caught, _deadline():
        warnings.simplefilter("always", SpecWarning)
        try:
            spec = load_spec(path)
            derivation = derive(spec) if derived else None
        except SpecError as exc:
            return _one_line(exc)
    for w in caught:
        if issubclass(w.category, SpecWarning):
            assert "\n" not in str(w.message), str(w.message)
    _assert_sound(spec, derivation)
    return None


def _assert_sound(spec, derivation) -> None:
    """What an accepted spec guarantees: finite defaults, positive masses and inertias (of a body with DOFs),
    known bodies, and
    (derived) one equation per DOF and one state per position, velocity and damper."""
    defaults = {p.symbol: p.value for p in spec.parameters.values()}
    assert all(math.isfinite(p.value) for p in spec.parameters.values()), "a non-finite default was accepted"
    for body in spec.bodies.values():
        for what, value in [("mass", body.mass), *((f"inertia {k}", v) for k, v in body.inertia.items())]:
            number = complex(sp.sympify(value).subs(defaults))
            positive = number.real > 0 or (number.real == 0 and not body.dofs)  # a body without DOFs may be massless
            assert number.imag == 0 and positive and math.isfinite(number.real), (
                f"body {body.name!r}: {what} = {number} was accepted"
            )
    known = set(spec.bodies)
    for element in spec.elements:
        for key in ("from", "to"):
            point = element.fields.get(key)
            if point is not None and hasattr(point, "body"):
                assert point.body in known, f"element {element.name!r}: unknown body {point.body!r} was accepted"
    if derivation is not None:
        n_dofs = sum(len(b.dofs) for b in spec.bodies.values())
        assert len(derivation.positions) == len(derivation.velocities) == n_dofs
        assert len(derivation.equations) == n_dofs
        n_series = sum(1 for e in spec.elements if e.kind == "series_damper")
        assert len(derivation.internal) == n_series


def test_writer_round_trips_the_shipped_specs():
    assert tomllib.loads(_dump(PAPER_DATA)) == PAPER_DATA
    assert tomllib.loads(_dump(SMALL_DATA)) == SMALL_DATA


def test_round_tripped_paper_spec_loads_as_the_original(work):
    spec = load_spec(_write(work, PAPER_DATA, "paper.toml"))
    assert [e.name for e in spec.elements] == [e.name for e in load_spec(PAPER).elements]


@settings(max_examples=60, **SETTINGS)
@given(data=mutants(PAPER_DATA, PAPER_PATHS, PAPER_STRINGS))
@pytest.mark.slow
def test_mutated_paper_spec_loads_or_fails_in_one_line(work, data):
    _load_or_refuse(_write(work, data, "paper.toml"), derived=False)


@settings(max_examples=100, **SETTINGS)
@given(data=mutants(SMALL_DATA, SMALL_PATHS, SMALL_STRINGS))
@pytest.mark.slow
def test_mutated_small_spec_loads_and_derives_or_fails_in_one_line(work, data):
    _load_or_refuse(_write(work, data, "single_wheelset.toml"), derived=True)


@settings(max_examples=60, **SETTINGS)
@given(
    cut=st.integers(0, len(SMALL.read_bytes())),
    drop=st.integers(0, 20),
    insert=st.one_of(st.binary(max_size=8), st.text(max_size=8).map(str.encode)),
)
def test_corrupted_text_fails_in_one_line(work, cut, drop, insert):
    raw = SMALL.read_bytes()
    path = work / "corrupt.toml"
    path.write_bytes(raw[:cut] + insert + raw[cut + drop :])
    _load_or_refuse(path, derived=True)


# ---------------------------------------------------------------------------
# Random expression text
# ---------------------------------------------------------------------------

TOKENS = [
    "x", "y", "a", "t", "pi", "sin", "cos", "exp", "log", "sqrt", "atan2", "min", "max", "abs", "sign",
    "0", "1", "2", "64", "65", "10000", "0.5", "1e308", "1e999999999", "1e-400", "9" * 40, ".5", "1.",
    "+", "-", "*", "/", "^", "**", "(", ")", ",", " ", "{", "}", "[", "]", ".", "__class__", "'", "α", "\n",
]  # fmt: skip
SYMBOLS = {name: sp.Symbol(name, real=True) for name in ("x", "y", "a", "t")} | {"pi": sp.pi}

expression_text = st.one_of(
    st.lists(st.sampled_from(TOKENS), max_size=40).map("".join),
    st.text(max_size=60),
    hostile_text,
    st.builds(lambda op, n: op.join(["x"] * n), st.sampled_from(["*", "+", "^", "-"]), st.integers(1, 300)),
    st.builds(lambda f, n: f + "(" * n + "x" + ")" * n, st.sampled_from(["", "exp", "-", "sin"]), st.integers(0, 80)),
    st.builds(lambda b, e, f: f"({b}^{e})^{f}", st.sampled_from(["x", "2", "1.5", "exp(x)"]), st.integers(-99, 99),
              st.integers(-99, 99)),
)  # fmt: skip


@settings(max_examples=150, **SETTINGS)
@given(text=expression_text)
def test_parse_expression_accepts_or_fails_in_one_line(text):
    with _deadline(5.0):
        try:
            result = parse_expression(text, SYMBOLS, where="spec.toml: element 'e', field 'f'")
        except ExpressionError as exc:
            assert _one_line(exc).startswith("spec.toml: element 'e', field 'f': ")
            return
    assert isinstance(result, sp.Expr)
    assert not result.has(sp.nan, sp.zoo, sp.oo, -sp.oo, sp.I)


# ---------------------------------------------------------------------------
# build_ode: everything accepted must also generate reasonable C code
# ---------------------------------------------------------------------------


class Accepted(Exception):
    """Raised by the stand-in for the compiler: the input passed every check."""


@pytest.fixture()
def no_compiler(monkeypatch: pytest.MonkeyPatch) -> None:
    """Replace compilation by C generation with a size check."""

    def generate_only(system, **kwargs):
        source = CModule(system, jacobian_chain(system)).source()
        assert len(source) < 2_000_000, len(source)
        raise Accepted

    monkeypatch.setattr(modelgen.ode, "cached_build", generate_only)


x_, y_ = sp.symbols("x y", real=True)
sympy_leaves = st.one_of(
    st.sampled_from([x_, y_, sp.pi, sp.E, sp.I, sp.oo, sp.nan, sp.zoo, sp.Integer(0), sp.Rational(1, 3)]),
    st.integers(-(2**70), 2**70).map(sp.Integer),
    st.floats(allow_nan=True, allow_infinity=True).map(sp.Float),
)
sympy_exprs = st.recursive(
    sympy_leaves,
    lambda e: st.one_of(
        st.builds(lambda a, b: sp.Add(a, b, evaluate=False), e, e),
        st.builds(lambda a, b: sp.Mul(a, b, evaluate=False), e, e),
        st.builds(lambda a, n: sp.Pow(a, n, evaluate=False), e, st.integers(-200, 200)),
        st.builds(lambda a: sp.exp(a, evaluate=False), e),
        st.builds(lambda a: sp.sin(a, evaluate=False), e),
        st.builds(lambda a: sp.Function("f")(a), e),
        st.builds(lambda a: sp.Piecewise((a, x_ > 0), (0, True), evaluate=False), e),
    ),
    max_leaves=12,
)  # unevaluated: building the input must not make SymPy compute anything


def _build_or_refuse(rhs: Any) -> None:
    with _deadline():
        try:
            modelgen.build_ode("hostile", ["x", "y"], [rhs, "x"], {"a": 1.0})
        except Accepted:
            return
        except ValueError as exc:  # ExpressionError for the right-hand sides
            assert _one_line(exc).startswith("build_ode 'hostile': rhs of x: ")
            return
    raise AssertionError("build_ode neither compiled nor refused")


@settings(max_examples=80, **SETTINGS)
@given(text=expression_text)
def test_build_ode_strings_compile_or_fail_in_one_line(no_compiler, text):
    _build_or_refuse(text)


@settings(max_examples=80, **SETTINGS)
@given(expr=sympy_exprs)
def test_build_ode_sympy_input_compiles_or_fails_in_one_line(no_compiler, expr):
    _build_or_refuse(expr)


# ---------------------------------------------------------------------------
# The command line: one line on stderr, non-zero status, no traceback
# ---------------------------------------------------------------------------

BAD_SPECS = {
    "format_field": ('name = "F_y{side}"', 'name = "F_y{side.__class__.__name__}"'),
    "unbalanced": ('moment = { z = "-I_wy*dphi_w*(dbeta_w - V/r_0)" }', 'moment = { z = "-I_wy*{" }'),
    "wrong_type": ('dofs = ["y", "psi", "beta"]', "dofs = 5"),
    "zero_mass": ('mass = "M_w"', "mass = 0"),
    "nan_value": ("K_y = { value = 1.0e6,", "K_y = { value = nan,"),
    "newline_name": ('name = "single_wheelset"', 'name = "single_wheelset\\n"'),
    "string_bool": ("bearing = true", 'bearing = "no"'),
    "reserved": ("W = {", "t = { value = 1.0 }\nW = {"),
    "huge_power": ('stiffness = "K_y"', 'stiffness = "(K_y^10000)^10000"'),
    "load_power": ('moment = { z = "-I_wy*dphi_w*(dbeta_w - V/r_0)" }', 'moment = { z = "dphi_w^1000" }'),
    "not_toml": ("[model]", "[model"),
}


@pytest.mark.parametrize("case", sorted(BAD_SPECS))
def test_cli_show_bad_spec_one_line_on_stderr(tmp_path, capsys, case):
    old, new = BAD_SPECS[case]
    text = SMALL.read_text()
    assert old in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new, 1))
    status = main(["show", "--spec", str(path)])
    out, err = capsys.readouterr()
    assert status != 0
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("modelgen") and ": bad.toml: " in lines[0], err  # the prefix is the CLI's business
    assert "Traceback" not in err


@pytest.mark.parametrize("target", ["missing.toml", "."])
def test_cli_show_missing_file_or_directory(tmp_path, capsys, target):
    status = main(["show", "--spec", str(tmp_path / target)])
    out, err = capsys.readouterr()
    assert status != 0 and out == ""
    assert len(err.splitlines()) == 1, err
    assert "no such file" in err or "is a directory" in err


@settings(max_examples=25, **SETTINGS)
@given(data=mutants(SMALL_DATA, SMALL_PATHS, SMALL_STRINGS))
def test_cli_show_on_mutants(work, capsys, data):
    path = _write(work, data, "cli.toml")
    refused = _load_or_refuse(path, derived=True)
    with warnings.catch_warnings(), _deadline():
        warnings.simplefilter("ignore", SpecWarning)
        status = main(["show", "--spec", str(path)])
    out, err = capsys.readouterr()
    if refused is None:
        assert status == 0, err
    else:
        assert status != 0
        lines = err.splitlines()
        assert len(lines) == 1 and lines[0].endswith(refused), err
