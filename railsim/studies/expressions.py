"""A study response written as an expression over the stored signals of one run, never ``eval``-ed.

In: the expression text (from a study file), the names of the run's time
series (output channels such as ``Y_L1``, ``Q_L1``, ``sumY_1``; states such as
``y_w1``; the time ``t``) and of its scalars (parameters such as ``M_c``, ``g``,
``V``); later the run itself.
Out: :class:`SignalExpression` — checked before any case runs (grammar, names,
one number as the result) and evaluated on a
:class:`~railsim.running.result.SimulationResult` to one float (SI units).

The text is parsed by :func:`modelgen.expr.parse_expression`, the project's
restricted grammar (numbers, names, ``+ - * / ^`` and parentheses; nothing is
executed), with the functions below as the only callable names; the SymPy tree
it returns is then evaluated here node by node with NumPy (no ``lambdify``):

- per sample (a series stays a series): ``abs``, ``sqrt``;
- reductions of a series to one number: ``max``, ``min`` (of one or more
  arguments: over all their samples), ``mean``, ``rms``, ``std``, ``ptp``
  (peak to peak), ``first``, ``last``.

A series must be reduced: ``max(abs(Y_L1))/mean(Q_L1)`` is one number,
``Y_L1/Q_L1`` is refused (it is a time series).

>>> e = SignalExpression.parse("max(abs(Y_L1))/mean(Q_L1)", series={"Y_L1", "Q_L1"})
>>> sorted(e.names)
['Q_L1', 'Y_L1']
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass

import numpy as np
import sympy

from modelgen.expr import ExpressionError, free_names, parse_expression
from railsim.errors import InputError, did_you_mean

__all__ = ["ELEMENTWISE", "REDUCTIONS", "SignalExpression", "SignalExpressionError"]


def _rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(a))))


#: Functions applied sample by sample (a series stays a series).
ELEMENTWISE: dict[str, Callable[[np.ndarray], np.ndarray]] = {"abs": np.abs, "sqrt": np.sqrt}
#: Reductions of a series to one number, by name.
REDUCTIONS: dict[str, Callable[[np.ndarray], float]] = {
    "max": lambda a: float(np.max(a)),
    "min": lambda a: float(np.min(a)),
    "mean": lambda a: float(np.mean(a)),
    "rms": _rms,
    "std": lambda a: float(np.std(a)),
    "ptp": lambda a: float(np.ptp(a)),
    "first": lambda a: float(a[0]),
    "last": lambda a: float(a[-1]),
}
#: Reductions that take several arguments (the extreme over all their samples).
VARIADIC = ("max", "min")


def _function_class(name: str) -> type:
    """An unevaluated SymPy function called ``name`` (one argument unless variadic), so that SymPy keeps it."""
    attrs = {} if name in VARIADIC else {"nargs": 1}
    return type(name, (sympy.Function,), attrs)


_CLASSES: dict[str, type] = {name: _function_class(name) for name in (*ELEMENTWISE, *REDUCTIONS)}
_BY_CLASS: dict[type, str] = {cls: name for name, cls in _CLASSES.items()}


class SignalExpressionError(InputError):
    """An expression that cannot be a response (one line: where, what, the text)."""


def _did_you_mean(name: str, known: Collection[str]) -> str:
    hint = did_you_mean(name, known)
    return f" ({hint})" if hint else ""


@dataclass(frozen=True)
class SignalExpression:
    """A parsed response expression (see the module docstring); build it with :meth:`parse`.

    Attributes
    ----------
    text : str
        The expression as written.
    tree : sympy.Expr
        The parsed expression (function nodes of this module, symbols, numbers).
    names : frozenset of str
        The signal and parameter names it uses.
    """

    text: str
    tree: sympy.Expr
    names: frozenset[str]

    @classmethod
    def parse(
        cls,
        text: object,
        *,
        series: Collection[str] | None = None,
        scalars: Collection[str] = (),
        where: str = "expr",
    ) -> SignalExpression:
        """Parse and check ``text``: grammar, names and that the result is one number.

        Parameters
        ----------
        text : str
            The expression.
        series : collection of str, optional
            Names of the run's time series (outputs, states, ``t``); None:
            the names not in ``scalars`` are checked, and whether the result
            is one number, when the run's names are known.
        scalars : collection of str
            Names of the run's scalars (parameters) [SI].
        where : str
            Prefix of every message (``"s.toml: [study] response expr"``).

        Raises
        ------
        SignalExpressionError
            One line: a syntax error (with its column), an unknown name (with
            the nearest known ones), an unknown function (with the valid
            ones), or a result that is a time series.
        """
        if not isinstance(text, str) or not text.strip():
            raise SignalExpressionError(f"{where}: expected an expression such as 'max(abs(Y_L1))/mean(Q_L1)'")
        try:
            names = free_names(text, where=where)
        except ExpressionError as exc:
            raise SignalExpressionError(str(exc)) from None
        functions = set(_CLASSES)
        for name in sorted(names):
            if name in functions:
                raise SignalExpressionError(f"{where}: {name!r} is a function: call it, {name}(...), in {text!r}")
            if series is not None and name not in series and name not in scalars:
                known = [*series, *scalars]
                raise SignalExpressionError(
                    f"{where}: unknown signal {name!r}{_did_you_mean(name, known)} in {text!r}; names are the run's "
                    "output channels (Y_L1, Q_L1, YQ_L1, sumY_1, ay_c, ...), states (y_w1, dy_w1, ...), t and "
                    "parameters (see `railsim info`)"
                )
        symbols = {name: sympy.Symbol(name) for name in names}
        try:
            tree = parse_expression(text, symbols, functions=_CLASSES, where=where)
        except ExpressionError as exc:
            reason = str(exc)
            if "unknown function" in reason:
                reason += f" (functions: {', '.join(_CLASSES)})"
            raise SignalExpressionError(reason) from None
        expr = cls(text, tree, frozenset(names))
        decidable = series is not None or names <= set(scalars)  # else: checked when the run's names are known
        if decidable and expr._is_series(expr.tree, set(scalars)):
            raise SignalExpressionError(
                f"{where}: {text!r} is a time series, not one number: reduce it with "
                f"{', '.join(REDUCTIONS)} (e.g. max(abs(...)))"
            )
        return expr

    @staticmethod
    def _is_series(node: sympy.Basic, scalars: set[str]) -> bool:
        """Whether ``node`` is a time series (True) or one number (False); unknown nodes are refused."""
        if isinstance(node, sympy.Symbol):
            return node.name not in scalars
        if isinstance(node, sympy.Number):
            return False
        name = _BY_CLASS.get(type(node))
        if name in REDUCTIONS:
            return False
        if isinstance(node, sympy.Add | sympy.Mul | sympy.Pow) or name in ELEMENTWISE:
            return any(SignalExpression._is_series(a, scalars) for a in node.args)
        raise SignalExpressionError(f"unsupported term {node} in an expression")  # not produced by the grammar

    def evaluate(self, series: Mapping[str, np.ndarray], scalars: Mapping[str, float], where: str = "expr") -> float:
        """The value of the expression on one run [SI units of its terms].

        Parameters
        ----------
        series : mapping of str to numpy.ndarray
            The run's time series by name (equal lengths, at least one sample).
        scalars : mapping of str to float
            The run's parameters [SI].
        where : str
            Prefix of every message.

        Raises
        ------
        SignalExpressionError
            A name the run does not hold, or a value that is not a finite number
            (an empty window, a square root of a negative number, 0/0).
        """
        missing = sorted(n for n in self.names if n not in series and n not in scalars)
        if missing:
            known = [*series, *scalars]
            raise SignalExpressionError(
                f"{where}: the run has no signal {missing[0]!r}{_did_you_mean(missing[0], known)} ({self.text!r})"
            )
        with np.errstate(all="ignore"):
            value = self._value(self.tree, series, scalars)
        value = float(np.asarray(value))
        if not np.isfinite(value):
            raise SignalExpressionError(f"{where}: {self.text!r} is not a finite number on this run ({value})")
        return value

    def _value(self, node: sympy.Basic, series, scalars):
        if isinstance(node, sympy.Symbol):
            return series[node.name] if node.name in series else float(scalars[node.name])
        if isinstance(node, sympy.Number):
            return float(node)
        if isinstance(node, sympy.Add):
            return sum(
                (self._value(a, series, scalars) for a in node.args[1:]), self._value(node.args[0], series, scalars)
            )
        if isinstance(node, sympy.Mul):
            out = self._value(node.args[0], series, scalars)
            for a in node.args[1:]:
                out = out * self._value(a, series, scalars)
            return out
        if isinstance(node, sympy.Pow):
            return np.power(self._value(node.args[0], series, scalars), self._value(node.args[1], series, scalars))
        name = _BY_CLASS[type(node)]
        args = [np.asarray(self._value(a, series, scalars), dtype=float) for a in node.args]
        if name in ELEMENTWISE:
            return ELEMENTWISE[name](args[0])
        data = np.concatenate([np.ravel(a) for a in args])
        if data.size == 0:
            return float("nan")
        return REDUCTIONS[name](data)
