"""``build_ode``: compile any explicit ODE system on demand.

In: a name, state names, right-hand sides (SymPy expressions or strings in
the restricted grammar of :mod:`modelgen.expr`) and parameters (names, or a
mapping from name to default value).
Out: a :class:`~modelgen.model.CompiledODE`, compiled into the user cache
(or loaded from it when the same system was built before).

Every input is checked before anything is compiled: names are identifiers
of at most :data:`MAX_NAME_LENGTH` characters (``ValueError``), and the
right-hand sides obey the limits of the expression grammar — text length,
tokens, nesting, exponents of variables, finite constants, nodes and depth
of the SymPy tree (:class:`~modelgen.expr.ExpressionError`, a ``ValueError``).
Messages are one line.
"""

from __future__ import annotations

import math
import numbers
import re
from collections.abc import Iterable, Mapping, Sequence

import sympy as sp

from modelgen.build import cached_build
from modelgen.errors import ModelInputError
from modelgen.expr import DEFAULT_FUNCTIONS, ExpressionError, check_expression, parse_expression, short_text
from modelgen.model import CompiledODE
from modelgen.system import ExplicitSystem

#: Longest name of a system, state, parameter or time variable.
MAX_NAME_LENGTH = 64
_IDENT = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
_SHOWN = 40

#: SymPy function classes a right-hand side given as a SymPy expression may use:
#: those of the grammar (``sqrt`` is a power).
_ALLOWED_FUNCTIONS = tuple(f for f in DEFAULT_FUNCTIONS.values() if isinstance(f, sp.FunctionClass))


def _show(value: object) -> str:
    """A short one-line ``repr`` for messages (the type name if there is none)."""
    try:
        text = repr(value)
    except ValueError:  # e.g. an integer of more than 4300 digits
        return f"<{type(value).__name__}>"
    return text if len(text) <= _SHOWN else text[: _SHOWN - 3] + "..."


def _name(name: object, what: str, where: str = "build_ode") -> str:
    """Check a name (str or Symbol) and return it as text."""
    text = name.name if isinstance(name, sp.Symbol) else name
    if not isinstance(text, str):
        raise ModelInputError(f"{where}: {what} name {_show(text)} is not a string")
    if not _IDENT.fullmatch(text):
        raise ModelInputError(f"{where}: {what} name {_show(text)} is not a valid identifier")
    if len(text) > MAX_NAME_LENGTH:
        raise ModelInputError(f"{where}: {what} name {_show(text)} is longer than {MAX_NAME_LENGTH} characters")
    return text


def _sequence(value: object, what: str, where: str) -> list:
    """A list of the items of `value`, which must be a list, tuple or other non-string iterable."""
    if isinstance(value, str | bytes) or not isinstance(value, Iterable):
        raise ModelInputError(f"{where}: {what} must be a list, got {type(value).__name__}")
    return list(value)


def _check_sympy(expr: sp.Basic, where: str) -> None:
    """Refuse SymPy constructs the grammar has no word for (then apply the grammar's limits)."""
    stack = [expr]
    seen = 0
    while stack:
        node = stack.pop()
        seen += 1
        if seen > 100_000:  # check_expression gives the proper message
            break
        if isinstance(node, sp.Symbol | sp.Number | sp.NumberSymbol | sp.Add | sp.Mul | sp.Pow):
            stack.extend(node.args)
        elif isinstance(node, _ALLOWED_FUNCTIONS):
            stack.extend(node.args)
        elif node is sp.I:
            raise ExpressionError("imaginary unit I (values must be real)", where=where)
        else:
            raise ExpressionError(
                f"unsupported SymPy object {type(node).__name__} {short_text(node)} (use numbers, symbols, "
                f"+ - * / ^ and {', '.join(DEFAULT_FUNCTIONS)})",
                where=where,
            )
    check_expression(expr, where=where)


def build_ode(
    name: str,
    states: Sequence[str | sp.Symbol],
    rhs: Sequence[str | sp.Expr],
    params: Sequence[str | sp.Symbol] | Mapping[str, float] = (),
    *,
    time: str = "t",
    verbose: bool = False,
) -> CompiledODE:
    """Compile ``dx/dt = rhs(t, x; p)`` and return the model.

    Parameters
    ----------
    name : str
        Identifier of the system (letters, digits, underscores; at most 64
        characters: it names the compiled module).
    states : sequence of str or Symbol
        State names in state-vector order.
    rhs : sequence of str or sympy.Expr
        One right-hand side per state.  Strings are parsed by the restricted
        grammar of :mod:`modelgen.expr` (numbers, declared names,
        ``+ - * / ^``, parentheses, a short list of functions); they are never
        evaluated as Python.  SymPy expressions may use the same constructs
        (numbers, ``pi``, ``E``, symbols, ``+ * **`` and the grammar's
        functions) and obey the same limits.
    params : sequence of str, or mapping of str to float
        Parameter names; with a mapping, the values are the defaults (finite
        numbers).
    time : str
        Name of the independent variable usable in ``rhs``.
    verbose : bool
        Report compilation on stderr.

    Returns
    -------
    CompiledODE
        With ``state_names``, ``param_names``, ``params``, ``rhs``,
        ``jacobian``; compiled once per distinct system and cached.

    Raises
    ------
    ValueError
        A name is not an identifier of at most 64 characters, names clash,
        the counts of states and right-hand sides differ, or a default is
        not a finite number.
    ExpressionError
        A right-hand side is not valid in the grammar or breaks one of its
        limits (see :mod:`modelgen.expr`).

    Examples
    --------
    >>> lorenz = build_ode("lorenz", ["x", "y", "z"],
    ...                    ["sigma*(y - x)", "x*(rho - z) - y", "x*y - beta*z"],
    ...                    {"sigma": 10.0, "rho": 28.0, "beta": 8/3})
    """
    name = _name(name, "model")
    where = f"build_ode {name!r}"
    state_syms = [sp.Symbol(_name(s, "state", where), real=True) for s in _sequence(states, "states", where)]
    param_list = _sequence(params, "params", where)
    param_syms = [sp.Symbol(_name(p, "parameter", where), real=True) for p in param_list]
    defaults: dict[str, float] = {}
    if isinstance(params, Mapping):
        for key, value in params.items():
            if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(float(value)):
                raise ModelInputError(
                    f"{where}: default of parameter {key!r} must be a finite number, got {_show(value)}"
                )
            defaults[key] = float(value)
    t = sp.Symbol(_name(time, "time", where), real=True)
    table: dict[str, sp.Symbol] = {s.name: s for s in (*state_syms, *param_syms, t)}
    if len(table) != len(state_syms) + len(param_syms) + 1:
        raise ModelInputError(f"{where}: state, parameter and time names must be distinct")
    rhs_list = _sequence(rhs, "rhs", where)
    if len(rhs_list) != len(state_syms):
        raise ModelInputError(f"{where}: {len(rhs_list)} right-hand sides for {len(state_syms)} states")
    exprs: list[sp.Expr] = []
    for s, r in zip(state_syms, rhs_list):
        rhs_where = f"{where}: rhs of {s.name}"
        if isinstance(r, str):
            exprs.append(parse_expression(r, table, where=rhs_where))
            continue
        if isinstance(r, bool) or not isinstance(r, sp.Expr | numbers.Real):
            shown = f" {_show(r)}" if isinstance(r, bool | complex | bytes | type(None)) else ""
            raise ExpressionError(
                f"expected a string or a SymPy expression, got {type(r).__name__}{shown}", where=rhs_where
            )
        if isinstance(r, sp.Expr):
            e = r
        else:
            e = sp.Integer(int(r)) if isinstance(r, numbers.Integral) else sp.Float(float(r))
        _check_sympy(e, rhs_where)
        e = e.xreplace({sym: table[sym.name] for sym in e.free_symbols if sym.name in table})
        check_expression(e, where=rhs_where)  # again: replacing the symbols re-evaluates, e.g. x*x -> x**2
        unknown = sorted(str(v) for v in e.free_symbols if v.name not in table)
        if unknown:
            raise ExpressionError(f"unknown symbol(s) {', '.join(unknown)}", where=rhs_where)
        exprs.append(e)
    system = ExplicitSystem(name=name, states=state_syms, params=param_syms, rhs=exprs, time=t)
    library, _ = cached_build(system, verbose=verbose)
    return CompiledODE(library, defaults)
