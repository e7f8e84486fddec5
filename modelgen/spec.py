"""Reading and validating topology specs (TOML force diagrams).

In: a TOML file under ``modelgen/vehicles/`` (format documented in
``modelgen/vehicles/README.md``).
Out: a validated :class:`Spec` — parameters with units and sources,
bodies with their degrees of freedom, runtime tables, named quantities and
force elements — with index families (``over``) expanded and every
expression parsed by the restricted grammar of :mod:`modelgen.expr`.

Every error is one line naming the file, the element and the field
(:class:`SpecError`); the file is checked before SymPy sees any of it:
the type of every field, names (identifiers of at most
:data:`MAX_NAME_LENGTH` characters, not :data:`RESERVED_NAMES`), ``{index}``
fields of names and expressions (only the family's index variables, filled
in by plain text substitution), the limits of the expression grammar, the
sizes of families and of the file, finite parameter values, positive
masses and inertias, non-negative stiffness and damping.  Parameters and
tables that nothing uses give a :class:`SpecWarning`.
"""

from __future__ import annotations

import itertools
import keyword
import math
import re
import stat
import tomllib
import warnings
from dataclasses import dataclass, field
from datetime import date, datetime, time
from pathlib import Path
from typing import Any

import sympy as sp

from modelgen.expr import DEFAULT_FUNCTIONS, ExpressionError, free_names, numeric_value, parse_expression

AXES = ("x", "y", "z")
#: Body coordinates: translations along and rotations about the track axes.
COORDINATES = {
    "y": ("translation", 1),
    "z": ("translation", 2),
    "phi": ("rotation", 0),
    "beta": ("rotation", 1),
    "psi": ("rotation", 2),
}
ELEMENT_KINDS = ("spring_damper", "series_damper", "pwl_spring", "wheel_rail_contact", "load")
TABLE_KINDS = ("pwl", "contact")
#: Top-level sections of a spec.
SECTIONS = ("model", "parameters", "body", "gravity", "table", "quantity", "element", "correction")
#: Parameters or quantities the contact element reads by name.
CONTACT_NAMES = ("a_0", "r_0", "mu", "G", "N_0", "V")

#: Longest name (model, parameter, body, table, quantity, element, state, index variable).
MAX_NAME_LENGTH = 64
#: Largest spec file, in bytes.
MAX_SPEC_BYTES = 1 << 20
#: Most members of one index family (the product of its groups).
MAX_FAMILY_SIZE = 1000
#: Most bodies, quantities and elements of a spec after family expansion.
MAX_ITEMS = 2_000
#: Most terms an attachment coordinate, a mass or gravity may expand to: the
#: derivation multiplies out lever arms and weights (``sp.expand``), and a
#: short text such as ``(a + b + c + d + e)^24`` would expand for hours.
MAX_EXPANDED_TERMS = 100
#: Names that parameters, tables and quantities cannot have: ``t`` (time) and
#: ``pi`` mean something in every expression, the functions of the grammar
#: are called by name, and SymPy's own constants and singletons would be
#: confusing in the equations.  ``E`` is allowed: the grammar gives it no
#: meaning, and ``paper.toml`` uses it as a length.
RESERVED_NAMES = frozenset({"t", "pi", *DEFAULT_FUNCTIONS, "I", "oo", "nan", "zoo", "S", "N", "O", "Q"})

#: Parameters a spec may declare for the record only, without a warning that
#: nothing uses them: ``H_c`` (height of the car body's centre of mass over
#: the track) is in the paper's Table 5, but its equations use the heights
#: relative to the bodies (``H_cb``, ``H_chx``, ...).  Other parameters that
#: only the Python layer reads are declared ``runtime = true``.
RECORD_ONLY_PARAMETERS = frozenset({"H_c"})

_IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
_BODY_NAME = re.compile(r"[A-Za-z][A-Za-z0-9]*")
_SUFFIX = re.compile(r"[A-Za-z0-9_]*")
_FIELD = re.compile(r"\{([^{}]*)\}")
_SHOWN = 40


class SpecError(ValueError):
    """A spec is invalid; the message is one line naming file, element and field."""


class SpecWarning(UserWarning):
    """A spec is valid but probably not what was meant (e.g. an unused parameter)."""


@dataclass(frozen=True)
class Parameter:
    """A runtime parameter of the model.

    ``signed`` allows a negative stiffness or damping built from it;
    ``runtime`` marks a parameter that only the Python layer reads (no
    warning that no expression uses it).
    """

    name: str
    value: float
    unit: str
    description: str
    source: str
    symbol: sp.Symbol
    signed: bool = False
    runtime: bool = False


@dataclass(frozen=True)
class Body:
    """A rigid body with its degrees of freedom."""

    name: str
    label: str
    mass: sp.Expr
    inertia: dict[str, sp.Expr]
    dofs: tuple[str, ...]
    constrained: tuple[str, ...]
    spin: str | None


@dataclass(frozen=True)
class Point:
    """An attachment point: body, offset from its centre of mass [m], bearing flag."""

    body: str
    at: tuple[sp.Expr, sp.Expr, sp.Expr]
    bearing: bool


@dataclass(frozen=True)
class Table:
    """A runtime table: ``pwl`` characteristic or ``contact`` geometry."""

    name: str
    kind: str
    slot: int
    x: tuple[float, ...] = ()
    y: tuple[float, ...] = ()
    x_unit: str = ""
    y_unit: str = ""
    description: str = ""
    source: str = ""


@dataclass(frozen=True)
class Quantity:
    """A named intermediate quantity (e.g. an aerodynamic force)."""

    name: str
    expr: sp.Expr
    unit: str
    description: str
    equation: str


@dataclass
class Element:
    """A force element after family expansion (fields depend on ``kind``)."""

    kind: str
    name: str
    label: str
    equation: str
    note: str
    fields: dict[str, Any] = field(default_factory=dict)


@dataclass
class Spec:
    """A validated topology spec."""

    path: Path
    name: str
    title: str
    description: str
    parameters: dict[str, Parameter]
    bodies: dict[str, Body]
    tables: dict[str, Table]
    quantities: list[Quantity]
    elements: list[Element]
    gravity: sp.Expr | None
    corrections: list[dict[str, str]]
    text: str

    def symbol(self, name: str) -> sp.Symbol:
        """The SymPy symbol of parameter ``name``."""
        return self.parameters[name].symbol


# ---------------------------------------------------------------------------
# Small helpers for messages
# ---------------------------------------------------------------------------


def _kind(value: object) -> str:
    """The TOML type of a value, for messages (``"a string"``, ``"an array"``, ...).

    Parameters
    ----------
    value : object
        A value read by :mod:`tomllib`.

    Returns
    -------
    str
        The type with its article.
    """
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int):
        return "an integer"
    if isinstance(value, float):
        return "a float"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, datetime | date | time):
        return "a date/time"
    return type(value).__name__


def _show(value: object) -> str:
    """A short one-line ``repr`` of a value for messages.

    Parameters
    ----------
    value : object
        Any value.

    Returns
    -------
    str
        ``repr(value)``, cut to about 40 characters with ``...``.
    """
    text = repr(value)
    return text if len(text) <= _SHOWN else text[: _SHOWN - 3] + "..."


def _brief(value: object) -> str:
    """A raw name as shown before it is validated, e.g. ``F_xf{side}{i}`` (``?`` if not a string)."""
    if not isinstance(value, str):
        return "?"
    text = " ".join(value.split())
    return text if len(text) <= _SHOWN else text[: _SHOWN - 3] + "..."


def _printable(text: str) -> str:
    """`text` itself if printable, else its ``repr`` (file names in messages stay on one line)."""
    return text if text.isprintable() else repr(text)


def _double(value: int | float) -> float | None:
    """`value` as a finite double, or ``None`` (``nan``, ``inf``, integers beyond the double range)."""
    try:
        number = float(value)
    except OverflowError:
        return None
    return number if math.isfinite(number) else None


def _expanded_terms(value: sp.Basic, limit: int) -> int:
    """Upper bound of the terms of ``sp.expand(value)``, capped at ``limit + 1``.

    A sum has the terms of its parts, a product their product, an integer
    power ``(k terms)^n`` the ``comb(n + k - 1, k - 1)`` monomials of degree
    ``n``; function arguments and other exponents are expanded too, so they
    must stay within the limit themselves.

    Parameters
    ----------
    value : sympy.Basic
        A parsed expression.
    limit : int
        The largest count of interest.

    Returns
    -------
    int
        The bound, or ``limit + 1`` if it exceeds `limit`.
    """
    over = limit + 1
    if isinstance(value, sp.Add):
        return min(over, sum(_expanded_terms(arg, limit) for arg in value.args))
    if isinstance(value, sp.Mul):
        total = 1
        for arg in value.args:
            total = min(over, total * _expanded_terms(arg, limit))
        return total
    if isinstance(value, sp.Pow) and isinstance(value.exp, sp.Integer):
        k = _expanded_terms(value.base, limit)
        n = abs(int(value.exp))
        return 1 if k <= 1 else min(over, math.comb(min(n, 10 * limit) + k - 1, k - 1))
    for arg in value.args:
        if _expanded_terms(arg, limit) > limit:
            return over
    return 1


def _fill(text: str, env: dict[str, Any]) -> str:
    """Substitute the ``{name}`` fields of `text` by the index values in `env`.

    Only ``{name}`` with a name of `env` is a field: no attribute or item
    access, format specifications, conversions or positional fields, and
    no ``{{`` escapes (no spec needs a literal brace).

    Parameters
    ----------
    text : str
        A name, label or expression of a family member.
    env : dict
        The index variables of the member and their values.

    Returns
    -------
    str
        The text with the fields filled in.

    Raises
    ------
    ValueError
        With a one-line reason (the caller adds file, element and field).
    """
    out: list[str] = []
    pos = 0
    for match in _FIELD.finditer(text):
        stray = text.find("}", pos, match.start())
        if stray >= 0:
            raise ValueError(f"unbalanced '}}' at column {stray + 1} in {_show(text)}")
        opening = text.rfind("{", pos, match.start())
        if opening >= 0:
            raise ValueError(f"unbalanced '{{' at column {opening + 1} in {_show(text)}")
        name = match.group(1)
        if name not in env:
            known = ", ".join(env) if env else "none: there is no 'over' here"
            if _IDENTIFIER.fullmatch(name):
                raise ValueError(f"unknown index variable {{{name}}} in {_show(text)} (index variables: {known})")
            raise ValueError(
                f"{_show(match.group())} is not an index field in {_show(text)}: write {{name}} with an index "
                f"variable ({known})"
            )
        out.append(text[pos : match.start()])
        out.append(str(env[name]))
        pos = match.end()
    rest = text[pos:]
    for char in "{}":
        index = rest.find(char)
        if index >= 0:
            raise ValueError(f"unbalanced {char!r} at column {pos + index + 1} in {_show(text)}")
    out.append(rest)
    return "".join(out)


# ---------------------------------------------------------------------------
# The reader: typed access to the TOML data with one-line errors
# ---------------------------------------------------------------------------


class _Reader:
    """Typed access to the TOML data of one spec; every error names the file."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.file = _printable(path.name)
        #: Values of the parameters, for the sign checks.
        self.values: dict[sp.Symbol, float] = {}
        #: Symbols of signed parameters and of quantities built from them.
        self.signed: set[sp.Symbol] = set()
        #: Names used by some expression or element (for the unused warnings).
        self.used: set[str] = set()
        self.items = 0

    def err(self, where: str, msg: str) -> SpecError:
        """A SpecError ``"<file>: <where>: <msg>"``."""
        return SpecError(f"{self.file}: {where}: {msg}")

    # -- plain values ----------------------------------------------------------

    def table(self, value: Any, where: str) -> dict[str, Any]:
        """`value`, which must be a TOML table."""
        if not isinstance(value, dict):
            raise self.err(where, f"must be a table, got {_kind(value)}")
        return value

    def tables(self, data: dict[str, Any], section: str) -> list[dict[str, Any]]:
        """The array of tables ``[[section]]`` (empty when absent)."""
        value = data.get(section, [])
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            got = _kind(value) if not isinstance(value, list) else "an array of other values"
            raise self.err(f"section '{section}'", f"must be an array of tables ([[{section}]] blocks), got {got}")
        return value

    def string(self, d: dict[str, Any], key: str, where: str, default: str | None = None) -> str:
        """The string field `key` of `d` (required when `default` is ``None``)."""
        if key not in d:
            if default is None:
                raise self.err(where, f"field {key!r} is missing")
            return default
        value = d[key]
        if not isinstance(value, str):
            raise self.err(f"{where}, field {key!r}", f"must be a string, got {_kind(value)}")
        return value

    def boolean(self, d: dict[str, Any], key: str, where: str) -> bool:
        """The boolean field `key` of `d` (default false); ``"no"`` or ``1`` are errors."""
        value = d.get(key, False)
        if not isinstance(value, bool):
            raise self.err(f"{where}, field {key!r}", f"must be true or false, got {_kind(value)} {_show(value)}")
        return value

    def strings(self, d: dict[str, Any], key: str, where: str) -> list[str]:
        """The array-of-strings field `key` of `d` (default empty)."""
        value = d.get(key, [])
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise self.err(f"{where}, field {key!r}", f"must be an array of strings, got {_kind(value)}")
        return value

    def numbers(self, d: dict[str, Any], key: str, where: str) -> tuple[float, ...]:
        """The array-of-finite-numbers field `key` of `d` (default empty)."""
        value = d.get(key, [])
        if not isinstance(value, list):
            raise self.err(f"{where}, field {key!r}", f"must be an array of numbers, got {_kind(value)}")
        out = []
        for i, v in enumerate(value):
            number = None if isinstance(v, bool) or not isinstance(v, int | float) else _double(v)
            if number is None:
                raise self.err(f"{where}, field '{key}[{i}]'", f"must be a finite number, got {_kind(v)} {_show(v)}")
            out.append(number)
        return tuple(out)

    def known_fields(self, d: dict[str, Any], allowed: set[str] | tuple[str, ...], where: str, extra: str = "") -> None:
        """Refuse a field of `d` that is not in `allowed`."""
        for key in d:
            if key not in allowed:
                raise self.err(where, f"unknown field {_show(key)}{extra}")

    def name(self, value: str, where: str, *, pattern: re.Pattern[str] = _IDENTIFIER, reserved: bool = False) -> str:
        """Check a (filled-in) name: pattern, length and, if asked, the reserved names."""
        what = "letters and digits" if pattern is _BODY_NAME else "an identifier (letters, digits, '_')"
        if not pattern.fullmatch(value):
            raise self.err(f"{where}, field 'name'", f"{_show(value)} must be {what}, starting with a letter")
        if len(value) > MAX_NAME_LENGTH:
            raise self.err(f"{where}, field 'name'", f"longer than {MAX_NAME_LENGTH} characters ({len(value)})")
        if reserved and value in RESERVED_NAMES:
            raise self.err(f"{where}, field 'name'", f"{value!r} is reserved (t, pi, function and SymPy names)")
        return value

    def fill(self, text: str, env: dict[str, Any], where: str) -> str:
        """:func:`_fill` with errors naming the file and `where`."""
        try:
            return _fill(text, env)
        except ValueError as exc:
            raise self.err(where, str(exc)) from None

    # -- expressions ------------------------------------------------------------

    def expr(self, text: Any, symbols: dict[str, Any], where: str, env: dict[str, Any]) -> sp.Expr:
        """Parse a number or an expression (with ``{index}`` fields filled in)."""
        if isinstance(text, bool) or not isinstance(text, int | float | str):
            raise self.err(where, f"expected a number or an expression, got {_kind(text)}")
        if isinstance(text, int | float):
            if _double(text) is None:
                raise self.err(where, f"must be a finite number, got {_show(text)}")
            value = sp.Float(text) if isinstance(text, float) else sp.Integer(text)
        else:
            table = dict(symbols)
            for k, v in env.items():
                if isinstance(v, int | float):
                    table[k] = sp.Integer(v) if isinstance(v, int) else sp.Float(v)
            filled = self.fill(text, env, where)
            try:
                value = parse_expression(filled, table, where=f"{self.file}: {where}")
            except ExpressionError as exc:
                raise SpecError(str(exc)) from None
        self.used.update(s.name for s in value.free_symbols)
        return value

    def load_text(self, value: Any, env: dict[str, Any], where: str) -> int | float | str:
        """Check a load component (a number, or an expression parsed later with the states)."""
        if isinstance(value, bool) or not isinstance(value, int | float | str):
            raise self.err(where, f"expected a number or an expression, got {_kind(value)}")
        if not isinstance(value, str):
            if _double(value) is None:
                raise self.err(where, f"must be a finite number, got {_show(value)}")
            return value
        filled = self.fill(value, env, where)
        try:
            self.used.update(free_names(filled, where=f"{self.file}: {where}"))
        except ExpressionError as exc:
            raise SpecError(str(exc)) from None
        return filled

    def constant(self, value: sp.Expr) -> float | None:
        """The value of an expression of numbers and parameters (``None`` if it has other symbols)."""
        if value.free_symbols - set(self.values):
            return None
        return numeric_value(value, self.values)

    def expandable(self, value: sp.Expr, where: str) -> None:
        """An expression the derivation multiplies out: at most ``MAX_EXPANDED_TERMS`` terms."""
        if _expanded_terms(value, MAX_EXPANDED_TERMS) > MAX_EXPANDED_TERMS:
            raise self.err(
                where,
                f"expands to more than {MAX_EXPANDED_TERMS} terms (lever arms, masses and gravity are multiplied "
                "out in the derivation)",
            )

    def positive(self, value: sp.Expr, raw: Any, where: str, *, allow_zero: bool) -> None:
        """A mass or inertia: a constant > 0 (>= 0 with `allow_zero`)."""
        number = self.constant(value)
        if number is None:
            raise self.err(where, f"must be a constant of numbers and parameters, got {_show(raw)}")
        if not math.isfinite(number) or number < 0 or (number == 0 and not allow_zero):
            bound = ">= 0" if allow_zero else "> 0"
            if isinstance(raw, str):
                raise self.err(where, f"must be {bound}, but {_show(raw)} is {number:g}")
            raise self.err(where, f"must be {bound}, got {raw!r}")

    def non_negative(self, value: sp.Expr, raw: Any, where: str) -> None:
        """A stiffness or damping: >= 0 unless built from a signed parameter (or not constant)."""
        if value.free_symbols & self.signed:
            return
        number = self.constant(value)
        if number is not None and math.isinf(number):
            raise self.err(where, f"{_show(raw)} is not finite with the parameters' values")
        if number is not None and (math.isnan(number) or number < 0):
            if isinstance(raw, str):
                got = f"but {_show(raw)} is {number:g} (declare its parameter signed = true to allow this)"
            else:
                got = f"got {raw!r} (use a parameter declared signed = true to allow this)"
            raise self.err(where, f"must be >= 0, {got}")

    # -- index families ------------------------------------------------------------

    def expand(self, d: dict[str, Any], where: str, symbols: dict[str, Any]) -> list[dict[str, Any]]:
        """Expand an ``over`` field: a group (zip of equal-length lists) or a list of groups (product)."""
        over = d.get("over")
        if over is None:
            return [{}]
        item = where
        where = f"{item}, field 'over'"
        groups = over if isinstance(over, list) else [over]
        if not groups:
            raise self.err(where, "must be a table of arrays or an array of such tables, got an empty array")
        seen: set[str] = set()
        expanded: list[list[dict[str, Any]]] = []
        total = 1
        for g in groups:
            if not isinstance(g, dict) or not g:
                raise self.err(where, f"each group must be a non-empty table of arrays, got {_kind(g)}")
            n = None
            for key, values in g.items():
                if not _IDENTIFIER.fullmatch(key) or len(key) > MAX_NAME_LENGTH:
                    raise self.err(where, f"index variable {_show(key)} must be an identifier")
                if key in RESERVED_NAMES or key in symbols:
                    raise self.err(where, f"index variable {key!r} hides the name {key!r} of the expressions")
                if key in seen:
                    raise self.err(where, f"index variable {key!r} is defined twice")
                seen.add(key)
                if not isinstance(values, list) or not values:
                    raise self.err(f"{item}, field 'over.{key}'", f"must be a non-empty array, got {_kind(values)}")
                if n is not None and len(values) != n:
                    raise self.err(where, "the arrays of one group must have equal lengths")
                n = len(values)
                for v in values:
                    self.index_value(v, f"{item}, field 'over.{key}'")
            assert n is not None
            total *= n
            if total > MAX_FAMILY_SIZE:
                raise self.err(where, f"the family has more than {MAX_FAMILY_SIZE} members")
            expanded.append([{k: v[i] for k, v in g.items()} for i in range(n)])
        out = []
        for combo in itertools.product(*expanded):
            env: dict[str, Any] = {}
            for part in combo:
                env.update(part)
            out.append(env)
        self.items += len(out)
        if self.items > MAX_ITEMS:
            raise self.err(where, f"the spec has more than {MAX_ITEMS} bodies, quantities and elements")
        return out

    def index_value(self, value: Any, where: str) -> None:
        """Check one value of an index variable: a finite number or a short printable string without braces."""
        if isinstance(value, bool) or not isinstance(value, int | float | str):
            raise self.err(where, f"index values must be strings or numbers, got {_kind(value)}")
        if isinstance(value, str):
            if "{" in value or "}" in value or not value.isprintable() or len(value) > MAX_NAME_LENGTH:
                raise self.err(where, f"index value {_show(value)} must be printable, without braces, short")
        elif _double(value) is None:
            raise self.err(where, f"index value {_show(value)} must be a finite number")


# ---------------------------------------------------------------------------
# Loading
# ---------------------------------------------------------------------------


def _read(path: Path) -> str:
    """The text of a spec file, or a one-line SpecError naming the path."""
    shown = _printable(str(path))
    try:
        info = path.stat()
    except (FileNotFoundError, NotADirectoryError):
        raise SpecError(f"{shown}: no such file") from None
    except OSError as exc:
        raise SpecError(f"{shown}: cannot read spec ({exc.strerror or type(exc).__name__})") from None
    if stat.S_ISDIR(info.st_mode):
        raise SpecError(f"{shown}: is a directory, not a spec file")
    if not stat.S_ISREG(info.st_mode):
        raise SpecError(f"{shown}: is not a regular file")
    if info.st_size > MAX_SPEC_BYTES:
        raise SpecError(f"{shown}: larger than {MAX_SPEC_BYTES} bytes ({info.st_size})")
    try:
        with path.open("rb") as f:
            raw = f.read(MAX_SPEC_BYTES + 1)
    except OSError as exc:
        raise SpecError(f"{shown}: cannot read spec ({exc.strerror or type(exc).__name__})") from None
    if len(raw) > MAX_SPEC_BYTES:
        raise SpecError(f"{shown}: larger than {MAX_SPEC_BYTES} bytes")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        where = f"byte 0x{raw[exc.start]:02x} at offset {exc.start}"
        raise SpecError(f"{_printable(path.name)}: not UTF-8 ({where})") from None


def load_spec(path: str | Path) -> Spec:
    """Read and validate a topology spec.

    Parameters
    ----------
    path : str or Path
        The TOML file.

    Returns
    -------
    Spec

    Raises
    ------
    SpecError
        With a one-line message naming the file, element and field.

    Warns
    -----
    SpecWarning
        For each parameter no expression or element uses (unless it is
        declared ``runtime = true``) and each table no element uses.
    """
    path = Path(path)
    text = _read(path)
    rd = _Reader(path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{rd.file}: not valid TOML ({' '.join(str(exc).split())})") from None
    except ValueError:  # tomllib's int() of a number with thousands of digits
        raise SpecError(f"{rd.file}: not valid TOML (a number has too many digits)") from None
    except RecursionError:  # arrays or inline tables nested thousands deep
        raise SpecError(f"{rd.file}: not valid TOML (arrays or tables nested too deeply)") from None
    for key in data:
        if key not in SECTIONS:
            raise rd.err("top level", f"unknown section {_show(key)} (sections: {', '.join(SECTIONS)})")

    model = rd.table(data.get("model", {}), "[model]")
    rd.known_fields(model, ("name", "title", "description"), "[model]")
    name = rd.name(rd.string(model, "name", "[model]"), "[model]")
    if keyword.iskeyword(name):
        raise rd.err("[model], field 'name'", f"{name!r} is a Python keyword (the name is used for the modules)")
    title = rd.string(model, "title", "[model]", name)
    description = rd.string(model, "description", "[model]", "")

    parameters = _parameters(rd, rd.table(data.get("parameters", {}), "[parameters]"))
    symbols: dict[str, Any] = {p: v.symbol for p, v in parameters.items()}
    symbols["pi"] = sp.pi
    symbols["t"] = sp.Symbol("t", real=True)

    bodies = _bodies(rd, rd.tables(data, "body"), symbols)
    states = {f"{prefix}{c}_{b.name}": b.name for b in bodies.values() for c in b.dofs for prefix in ("", "d")}
    for pname in parameters:
        if pname in states:
            raise rd.err(f"parameter {pname!r}", f"the name is also a state of body {states[pname]!r}")
    tables = _tables(rd, rd.tables(data, "table"))
    quantities = _quantities(rd, rd.tables(data, "quantity"), symbols, states)

    spec = Spec(path, name, title, description, parameters, bodies, tables, quantities, [], None, [], text)

    if "gravity" in data:
        grav = rd.table(data["gravity"], "[gravity]")
        rd.known_fields(grav, ("g",), "[gravity]")
        if "g" not in grav:
            raise rd.err("[gravity]", "field 'g' is missing")
        spec.gravity = rd.expr(grav["g"], symbols, "[gravity], field 'g'", {})
        rd.expandable(spec.gravity, "[gravity], field 'g'")
        for b in bodies.values():  # the weight m g of every body is multiplied out
            rd.expandable(b.mass * spec.gravity, f"body {b.name!r}, field 'mass' (times [gravity] g)")

    for k, cdef in enumerate(rd.tables(data, "correction")):
        where = f"correction #{k + 1}"
        rd.known_fields(cdef, ("equation", "body", "text"), where)
        for key in cdef:
            rd.string(cdef, key, where)
        if "body" in cdef and cdef["body"] not in bodies:
            raise rd.err(f"{where}, field 'body'", f"unknown body {_show(cdef['body'])}")
        spec.corrections.append(dict(cdef))

    names: set[str] = set()
    for k, edef in enumerate(rd.tables(data, "element")):
        base = f"element #{k + 1} ({_brief(edef.get('name'))})"
        kind = edef.get("kind")
        if kind not in ELEMENT_KINDS:
            raise rd.err(base + ", field 'kind'", f"must be one of {', '.join(ELEMENT_KINDS)}, got {_show(kind)}")
        for env in rd.expand(edef, base, symbols):
            el = _element(rd, spec, kind, edef, env, symbols, base, states)
            if el.name in names:
                raise rd.err(f"element {el.name!r}", "the name is used twice")
            names.add(el.name)
            spec.elements.append(el)

    _warn_unused(rd, spec)
    return spec


def _parameters(rd: _Reader, section: dict[str, Any]) -> dict[str, Parameter]:
    """Read ``[parameters]``."""
    parameters: dict[str, Parameter] = {}
    for pname, pdef in section.items():
        where = f"parameter {_show(pname)}"
        if not _IDENTIFIER.fullmatch(pname):
            raise rd.err(where, "the name must be an identifier (letters, digits, '_'), starting with a letter")
        if len(pname) > MAX_NAME_LENGTH:
            raise rd.err(where, f"the name is longer than {MAX_NAME_LENGTH} characters ({len(pname)})")
        if pname in RESERVED_NAMES:
            raise rd.err(where, f"the name {pname!r} is reserved (t, pi, function and SymPy names)")
        if not isinstance(pdef, dict):
            raise rd.err(where, f"must be a table {{ value = ..., unit = ... }}, got {_kind(pdef)}")
        rd.known_fields(pdef, ("value", "unit", "description", "source", "signed", "runtime"), where)
        if "value" not in pdef:
            raise rd.err(where, "field 'value' is missing")
        value = pdef["value"]
        number = None if isinstance(value, bool) or not isinstance(value, int | float) else _double(value)
        if number is None:
            raise rd.err(where + ", field 'value'", f"must be a finite number, got {_kind(value)} {_show(value)}")
        symbol = sp.Symbol(pname, real=True)
        parameters[pname] = Parameter(
            pname,
            number,
            rd.string(pdef, "unit", where, ""),
            rd.string(pdef, "description", where, ""),
            rd.string(pdef, "source", where, ""),
            symbol,
            rd.boolean(pdef, "signed", where),
            rd.boolean(pdef, "runtime", where),
        )
        rd.values[symbol] = number
        if parameters[pname].signed:
            rd.signed.add(symbol)
    return parameters


def _bodies(rd: _Reader, section: list[dict[str, Any]], symbols: dict[str, Any]) -> dict[str, Body]:
    """Read the ``[[body]]`` blocks."""
    bodies: dict[str, Body] = {}
    allowed = ("name", "over", "label", "mass", "inertia", "dofs", "constrained", "spin")
    for k, bdef in enumerate(section):
        base = f"body #{k + 1} ({_brief(bdef.get('name'))})"
        raw_name = rd.string(bdef, "name", base)
        for env in rd.expand(bdef, base, symbols):
            bname = rd.name(rd.fill(raw_name, env, base + ", field 'name'"), base, pattern=_BODY_NAME)
            where = f"body {bname!r}"
            if bname in bodies:
                raise rd.err(where, "defined twice")
            rd.known_fields(bdef, allowed, where)
            dofs = tuple(rd.strings(bdef, "dofs", where))
            constrained = tuple(rd.strings(bdef, "constrained", where))
            for key, coords in (("dofs", dofs), ("constrained", constrained)):
                for c in coords:
                    if c not in COORDINATES:
                        raise rd.err(
                            f"{where}, field '{key}'", f"unknown coordinate {_show(c)} (use {', '.join(COORDINATES)})"
                        )
                    if coords.count(c) > 1:
                        raise rd.err(f"{where}, field '{key}'", f"coordinate {c!r} is listed twice")
            if set(dofs) & set(constrained):
                raise rd.err(where, "a coordinate cannot be both a DOF and constrained")
            fixed = not dofs
            inertia = {}
            for ax, val in rd.table(bdef.get("inertia", {}), where + ", field 'inertia'").items():
                if ax not in AXES:
                    raise rd.err(where + ", field 'inertia'", f"unknown axis {_show(ax)} (use x, y or z)")
                field_where = f"{where}, field 'inertia.{ax}'"
                inertia[ax] = rd.expr(val, symbols, field_where, env)
                rd.positive(inertia[ax], val, field_where, allow_zero=fixed)
            for c in dofs:
                kind, ax = COORDINATES[c]
                if kind == "rotation" and AXES[ax] not in inertia:
                    raise rd.err(where + ", field 'inertia'", f"rotational DOF {c!r} needs inertia.{AXES[ax]}")
            spin = bdef.get("spin")
            if spin is not None:
                if not isinstance(spin, str) or spin not in dofs:
                    raise rd.err(where + ", field 'spin'", f"{_show(spin)} is not one of its DOFs")
                if COORDINATES[spin][0] != "rotation":
                    raise rd.err(where + ", field 'spin'", f"{spin!r} is not a rotation (use phi, beta or psi)")
            if "mass" not in bdef:
                raise rd.err(where, "field 'mass' is missing")
            mass = rd.expr(bdef["mass"], symbols, where + ", field 'mass'", env)
            rd.positive(mass, bdef["mass"], where + ", field 'mass'", allow_zero=fixed)
            rd.expandable(mass, where + ", field 'mass'")
            label = rd.fill(rd.string(bdef, "label", where, bname), env, where + ", field 'label'")
            bodies[bname] = Body(bname, label, mass, inertia, dofs, constrained, spin)
    return bodies


def _tables(rd: _Reader, section: list[dict[str, Any]]) -> dict[str, Table]:
    """Read the ``[[table]]`` blocks."""
    tables: dict[str, Table] = {}
    slots = {"pwl": 0, "contact": 0}
    common = ("name", "kind", "description", "source")
    for k, tdef in enumerate(section):
        base = f"table #{k + 1} ({_brief(tdef.get('name'))})"
        tname = rd.name(rd.string(tdef, "name", base), base, reserved=True)
        where = f"table {tname!r}"
        kind = tdef.get("kind")
        if kind not in TABLE_KINDS:
            raise rd.err(where + ", field 'kind'", f"must be one of {', '.join(TABLE_KINDS)}, got {_show(kind)}")
        if tname in tables:
            raise rd.err(where, "defined twice")
        allowed = (*common, "x", "y", "x_unit", "y_unit") if kind == "pwl" else common
        rd.known_fields(tdef, allowed, where, f" for kind {kind!r}")
        xs = rd.numbers(tdef, "x", where)
        ys = rd.numbers(tdef, "y", where)
        if kind == "pwl":
            if len(xs) < 2 or len(xs) != len(ys):
                raise rd.err(where + ", field 'x'", "needs at least two points and as many y values")
            if xs[0] != 0.0 or ys[0] != 0.0:
                raise rd.err(where + ", field 'x'", "an odd-symmetric characteristic starts at (0, 0)")
            if any(b <= a for a, b in zip(xs, xs[1:])):
                raise rd.err(where + ", field 'x'", "abscissae must be strictly increasing")
            if any(b < a for a, b in zip(ys, ys[1:])):
                raise rd.err(where + ", field 'y'", "values must be non-decreasing")
        tables[tname] = Table(
            tname,
            kind,
            slots[kind],
            xs,
            ys,
            rd.string(tdef, "x_unit", where, ""),
            rd.string(tdef, "y_unit", where, ""),
            rd.string(tdef, "description", where, ""),
            rd.string(tdef, "source", where, ""),
        )
        slots[kind] += 1
    return tables


def _quantities(
    rd: _Reader, section: list[dict[str, Any]], symbols: dict[str, Any], states: dict[str, str]
) -> list[Quantity]:
    """Read the ``[[quantity]]`` blocks (adds their symbols to `symbols`)."""
    quantities: list[Quantity] = []
    allowed = ("name", "over", "value", "unit", "description", "equation")
    for k, qdef in enumerate(section):
        base = f"quantity #{k + 1} ({_brief(qdef.get('name'))})"
        raw_name = rd.string(qdef, "name", base)
        for env in rd.expand(qdef, base, symbols):
            qname = rd.name(rd.fill(raw_name, env, base + ", field 'name'"), base, reserved=True)
            where = f"quantity {qname!r}"
            if qname in symbols or qname in states:
                raise rd.err(where + ", field 'name'", "must be a new name (not a parameter, quantity or state)")
            rd.known_fields(qdef, allowed, where)
            if "value" not in qdef:
                raise rd.err(where, "field 'value' is missing")
            e = rd.expr(qdef["value"], symbols, where + ", field 'value'", env)
            sym = sp.Symbol(qname, real=True)
            description = rd.fill(rd.string(qdef, "description", where, ""), env, where + ", field 'description'")
            unit = rd.string(qdef, "unit", where, "")
            quantities.append(Quantity(qname, e, unit, description, rd.string(qdef, "equation", where, "")))
            symbols[qname] = sym
            if e.free_symbols & rd.signed:
                rd.signed.add(sym)
            number = rd.constant(e)
            if number is not None and math.isfinite(number):
                rd.values[sym] = number
    return quantities


def _warn_unused(rd: _Reader, spec: Spec) -> None:
    """Warn about parameters and tables nothing uses."""
    for p in spec.parameters.values():
        if p.name not in rd.used and not p.runtime and p.name not in RECORD_ONLY_PARAMETERS:
            warnings.warn(
                f"{rd.file}: parameter {p.name!r} is not used by any expression or element "
                "(declare it runtime = true if only the Python layer reads it)",
                SpecWarning,
                stacklevel=3,
            )
    for t in spec.tables.values():
        if t.name not in rd.used:
            warnings.warn(f"{rd.file}: table {t.name!r} is not used by any element", SpecWarning, stacklevel=3)


def _body_ref(rd: _Reader, spec: Spec, value: Any, where: str, env: dict[str, Any]) -> str:
    if not isinstance(value, str):
        raise rd.err(where, f"must name a body, got {_kind(value)}")
    b = rd.fill(value, env, where)
    if b not in spec.bodies:
        raise rd.err(where, f"unknown body {_show(b)}")
    return b


def _point(rd: _Reader, spec: Spec, pdef: Any, element: str, key: str, env, symbols) -> Point:
    where = f"{element}, field '{key}'"
    if not isinstance(pdef, dict):
        raise rd.err(where, f"must be a table with 'body' and 'at', got {_kind(pdef)}")
    for k in pdef:
        if k not in ("body", "at", "bearing"):
            raise rd.err(f"{element}, field '{key}.{_brief(k)}'", "unknown field")
    body = _body_ref(rd, spec, pdef.get("body"), f"{element}, field '{key}.body'", env)
    at = pdef.get("at", [0, 0, 0])
    if not isinstance(at, list) or len(at) != 3:
        raise rd.err(f"{element}, field '{key}.at'", "must be a list of three coordinates [x, y, z]")
    coords = tuple(rd.expr(a, symbols, f"{element}, field '{key}.at[{i}]'", env) for i, a in enumerate(at))
    for i, c in enumerate(coords):
        rd.expandable(c, f"{element}, field '{key}.at[{i}]'")
    bearing = pdef.get("bearing", False)
    if not isinstance(bearing, bool):
        got = f"{_kind(bearing)} {_show(bearing)}"
        raise rd.err(f"{element}, field '{key}.bearing'", f"must be true or false, got {got}")
    return Point(body, coords, bearing)


_ELEMENT_FIELDS = {
    "spring_damper": {"from", "to", "axis", "stiffness", "damping", "preload"},
    "series_damper": {"spring_end", "damper_end", "axis", "stiffness", "characteristic", "state"},
    "pwl_spring": {"from", "to", "axis", "characteristic"},
    "wheel_rail_contact": {"wheelset", "table", "suffix"},
    "load": {"body", "force", "moment"},
}


def _element(
    rd: _Reader,
    spec: Spec,
    kind: str,
    edef: dict,
    env: dict,
    symbols: dict,
    base: str,
    states: dict[str, str],
) -> Element:
    name = rd.name(rd.fill(rd.string(edef, "name", base), env, base + ", field 'name'"), base)
    where = f"element {name!r}"
    allowed = _ELEMENT_FIELDS[kind] | {"kind", "name", "label", "equation", "note", "over"}
    rd.known_fields(edef, allowed, where, f" for kind {kind!r}")
    el = Element(
        kind,
        name,
        rd.fill(rd.string(edef, "label", where, ""), env, where + ", field 'label'"),
        rd.string(edef, "equation", where, ""),
        rd.fill(rd.string(edef, "note", where, ""), env, where + ", field 'note'"),
    )
    f = el.fields

    def axis(key: str = "axis") -> str:
        a = edef.get(key)
        if a not in AXES:
            raise rd.err(f"{where}, field '{key}'", f"unknown axis {_show(a)} (use x, y or z)")
        return a

    def table(key: str, kind_: str) -> str:
        t = edef.get(key)
        if not isinstance(t, str) or t not in spec.tables:
            raise rd.err(f"{where}, field '{key}'", f"unknown table {_show(t)}")
        if spec.tables[t].kind != kind_:
            raise rd.err(f"{where}, field '{key}'", f"table {t!r} is not a {kind_} table")
        rd.used.add(t)
        return t

    def required(key: str) -> Any:
        if key not in edef:
            raise rd.err(where, f"field {key!r} is missing")
        return edef[key]

    def expression(key: str, default: Any = None, *, sign: bool = False) -> sp.Expr:
        raw = required(key) if default is None else edef.get(key, default)
        value = rd.expr(raw, symbols, f"{where}, field '{key}'", env)
        if sign:
            rd.non_negative(value, raw, f"{where}, field '{key}'")
        return value

    if kind == "spring_damper":
        f["from"] = _point(rd, spec, required("from"), where, "from", env, symbols)
        f["to"] = _point(rd, spec, required("to"), where, "to", env, symbols)
        f["axis"] = axis()
        f["stiffness"] = expression("stiffness", 0, sign=True)
        f["damping"] = expression("damping", 0, sign=True)
        f["preload"] = expression("preload", 0)
    elif kind == "series_damper":
        f["spring_end"] = _point(rd, spec, required("spring_end"), where, "spring_end", env, symbols)
        f["damper_end"] = _point(rd, spec, required("damper_end"), where, "damper_end", env, symbols)
        f["axis"] = axis()
        f["stiffness"] = expression("stiffness", sign=True)
        f["characteristic"] = table("characteristic", "pwl")
        raw = required("state")
        if not isinstance(raw, str):
            raise rd.err(where + ", field 'state'", f"must be a string, got {_kind(raw)}")
        st = rd.fill(raw, env, where + ", field 'state'")
        if not _IDENTIFIER.fullmatch(st) or len(st) > MAX_NAME_LENGTH or st in RESERVED_NAMES:
            raise rd.err(where + ", field 'state'", f"{_show(st)} must be an identifier")
        if st in symbols or st in states:
            raise rd.err(where + ", field 'state'", f"{st!r} must be a new identifier")
        f["state"] = st
    elif kind == "pwl_spring":
        f["from"] = _point(rd, spec, required("from"), where, "from", env, symbols)
        f["to"] = _point(rd, spec, required("to"), where, "to", env, symbols)
        f["axis"] = axis()
        f["characteristic"] = table("characteristic", "pwl")
    elif kind == "wheel_rail_contact":
        w = _body_ref(rd, spec, required("wheelset"), where + ", field 'wheelset'", env)
        body = spec.bodies[w]
        if set(body.constrained) != {"z", "phi"} or body.spin is None or not {"y", "psi"} <= set(body.dofs):
            raise rd.err(
                where + ", field 'wheelset'", f"body {w!r} must have DOFs y, psi and a spin DOF, and constrained z, phi"
            )
        f["wheelset"] = w
        f["table"] = table("table", "contact")
        suffix = rd.fill(rd.string(edef, "suffix", where, ""), env, where + ", field 'suffix'")
        if not _SUFFIX.fullmatch(suffix) or len(suffix) > MAX_NAME_LENGTH // 2:
            raise rd.err(where + ", field 'suffix'", f"{_show(suffix)} must be a few letters, digits or '_'")
        f["suffix"] = suffix
        for p in CONTACT_NAMES:
            if p not in symbols:
                raise rd.err(where, f"the contact element needs a parameter or quantity named {p!r}")
        rd.used.update(CONTACT_NAMES)
    elif kind == "load":
        f["body"] = _body_ref(rd, spec, required("body"), where + ", field 'body'", env)
        for key in ("force", "moment"):
            comps = edef.get(key, {})
            if not isinstance(comps, dict):
                raise rd.err(f"{where}, field '{key}'", f"must be a table of axis = expression, got {_kind(comps)}")
            out = {}
            for ax, val in comps.items():
                if ax not in AXES:
                    raise rd.err(f"{where}, field '{key}.{_brief(ax)}'", "unknown axis (use x, y or z)")
                # checked and filled in here; parsed in the derivation, where the state names exist
                out[ax] = rd.load_text(val, env, f"{where}, field '{key}.{ax}'")
            f[key] = out
        f["env"] = env
    return el
