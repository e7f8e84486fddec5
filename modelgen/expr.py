"""Safe parser for the small expression language used in modelgen specs.

Expression text that comes from data files (TOML vehicle specs) or from users
is turned into SymPy expressions by a hand-written tokenizer and a
recursive-descent parser.  The text is never handed to ``eval``, ``exec``,
``sympify`` or ``parse_expr``; only the constructs listed below are
recognised and everything else is rejected with an :class:`ExpressionError`.

Grammar
-------
In EBNF, with whitespace (space, tab, newline, carriage return, form feed,
vertical tab) ignored between tokens::

    expression := term (("+" | "-") term)*
    term       := unary (("*" | "/") unary)*
    unary      := ("+" | "-") unary | power
    power      := primary (("^" | "**") unary)?
    primary    := NUMBER
                | NAME
                | NAME "(" [expression ("," expression)*] ")"
                | "(" expression ")"
    NAME       := [A-Za-z_][A-Za-z0-9_]*
    NUMBER     := ([0-9]+ "." [0-9]* | "." [0-9]+ | [0-9]+) ([eE] [+-]? [0-9]+)?

Consequences of this grammar:

* ``+ - * /`` are left-associative: ``a - b - c`` is ``(a - b) - c`` and
  ``a/b/c`` is ``(a/b)/c``.
* ``^`` (and its synonym ``**``) is right-associative and binds tighter than
  a unary sign on its left: ``2^3^2`` is ``2^9 = 512`` and ``-x^2`` is
  ``-(x^2)``.  A signed exponent is allowed: ``x^-1`` is ``1/x``.
* Numbers without a decimal point or exponent become :class:`sympy.Integer`.
  Numbers with a decimal point or an exponent (``0.5``, ``.5``, ``1.``,
  ``1.5e-3``, ``2E6``) become ``sympy.Float(lexeme, 17)``, i.e. a Float with
  17 significant decimal digits built from the *text* of the literal (never
  through a Python ``float``).  ``2E6`` is therefore a Float, as in Python.
* A NAME not followed by ``(`` is a symbol and must be declared in the
  ``symbols`` mapping given to :func:`parse_expression`; its value (a SymPy
  expression, a Symbol, an ``int`` or a ``float``) is substituted.
* A NAME followed by ``(`` is a function call and must be declared in the
  ``functions`` mapping (default :data:`DEFAULT_FUNCTIONS`); the number of
  arguments is checked.
* Identifiers that start with ``__`` are always rejected, even if declared.
  Python keywords mean nothing here: ``lambda`` or ``import`` are ordinary
  identifiers that must be declared like any other symbol.
* Anything else is an error: quotes, ``.`` after a name (attribute access),
  ``[ ]``, ``{ }``, ``=``, ``;``, ``:``, ``%``, ``@``, ``//``, ``!``, ``&``,
  ``|``, ``~``, ``<``, ``>``, commas outside a call, implicit multiplication
  (``2x``, ``2(x)``, ``x y``), non-ASCII characters, and so on.

Error messages are a single line of the form
``<where>: <reason> at column <n> in '<text>'``; columns are 1-based
character offsets into the whole text (newlines count as one character).

Besides syntax, the parser refuses inputs that would make SymPy (or the C
code generated from the result) do unbounded work, or that produce values a
double cannot hold.  Each limit has its own message:

* text longer than ``MAX_LENGTH`` characters, more than ``MAX_TOKENS``
  tokens, nesting deeper than ``MAX_NESTING`` levels;
* a number literal that is not a finite, non-underflowing double
  (``1e999999999``);
* a power of a non-constant base whose exact exponent has a numerator above
  ``MAX_EXPONENT`` -- also when it arises by combination, as in
  ``(x^64)^64`` or ``x*x*...*x`` (the C printer writes integer powers as
  products, so ``x^100000000`` would be a gigabyte of C);
* exact powers of numbers whose exponent numerator exceeds
  ``MAX_EXACT_EXPONENT`` or whose exact result would exceed
  ``MAX_EXACT_POWER_BITS`` bits;
* a constant (sub)expression whose value is not a finite real double
  (``exp(1000)``, ``2^2000``, ``sqrt(-1)``), checked as the expression is
  built, so that SymPy never has to evaluate a gigantic number such as
  ``exp(exp(exp(10.0)))``;
* division by an exact zero, and results that contain ``zoo`` or ``nan``;
* a result with more than ``MAX_NODES`` nodes, deeper than
  ``MAX_TREE_DEPTH``, or whose derivative (the Jacobian needs it) could
  have more than ``MAX_DERIVATIVE_NODES`` nodes, as for a product of
  hundreds of variable factors; an integer above ``2^63 - 1``, which the C
  printer would write as a literal the compiler truncates
  (:func:`check_expression`, which also checks SymPy expressions that do
  not come from text).

Examples
--------
>>> import sympy
>>> x, k = sympy.symbols("x k")
>>> parse_expression("-k*x^2 + sin(x)/2", {"x": x, "k": k})
-k*x**2 + sin(x)/2
>>> sorted(free_names("m_c*g + atan2(y, x)"))
['g', 'm_c', 'x', 'y']
"""

from __future__ import annotations

import inspect
import math
import re
import reprlib
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

import sympy

from modelgen.errors import ModelInputError

__all__ = [
    "DEFAULT_FUNCTIONS",
    "MAX_EXACT_EXPONENT",
    "MAX_EXACT_POWER_BITS",
    "MAX_EXPONENT",
    "MAX_DERIVATIVE_NODES",
    "MAX_LENGTH",
    "MAX_NESTING",
    "MAX_NODES",
    "MAX_TOKENS",
    "MAX_TREE_DEPTH",
    "ExpressionError",
    "check_expression",
    "free_names",
    "numeric_value",
    "parse_expression",
    "short_text",
]

#: Maximum length of an expression text, in characters.
MAX_LENGTH: int = 10_000
#: Maximum number of tokens of an expression text.
MAX_TOKENS: int = 5_000
#: Maximum nesting of parentheses, calls, unary signs and powers.
MAX_NESTING: int = 64
#: Largest ``|numerator|`` of an exact exponent of a non-constant base,
#: including combined powers such as ``(x^8)^8``.
MAX_EXPONENT: int = 64
#: Maximum number of nodes of a SymPy expression tree.
MAX_NODES: int = 10_000
#: Maximum depth of a SymPy expression tree.
MAX_TREE_DEPTH: int = 200
#: Maximum estimated nodes of the derivative of an expression (the Jacobian
#: differentiates every right-hand side; a product of n variable factors has
#: a derivative of n products).
MAX_DERIVATIVE_NODES: int = 100_000
#: Largest ``|numerator|`` accepted for an exact (Integer/Rational) exponent.
MAX_EXACT_EXPONENT: int = 10_000
#: Largest estimated size, in bits, of an exact power of a rational number.
MAX_EXACT_POWER_BITS: int = 10_000

#: Largest finite double; constants beyond it are rejected.
_DOUBLE_MAX = sys.float_info.max
#: Exact numbers (numerator or denominator) of more bits do not fit a double.
_DOUBLE_BITS = 1024
#: The C printer writes integers of 2^53 and more as integer literals: beyond
#: 64 bits the compiler would truncate them (with only a warning).
_C_INTEGER_MAX = 2**63 - 1
_MAX_SHOWN_TEXT = 160
_MAX_SHOWN_TOKEN = 40
_WHITESPACE = frozenset(" \t\n\r\f\v")
_NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_NUMBER_RE = re.compile(r"(?:[0-9]+\.[0-9]*|\.[0-9]+|[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NUMBER_TAIL_RE = re.compile(r"[A-Za-z0-9_.]+")
_SINGLE_CHAR_TOKENS = {
    "+": "op",
    "-": "op",
    "*": "op",
    "/": "op",
    "^": "op",
    "(": "lparen",
    ")": "rparen",
    ",": "comma",
}


def _one_line(text: str) -> str:
    """Collapse all whitespace runs (including newlines) of ``text`` to single spaces."""
    return " ".join(text.split())


def _show_text(text: str) -> str:
    """``repr`` of expression text for an error message, shortened with ``...`` when very long."""
    if len(text) > _MAX_SHOWN_TEXT:
        return repr(text[: _MAX_SHOWN_TEXT - 3]) + "..."
    return repr(text)


def _quote(token: str) -> str:
    """``repr`` of a token for an error message, shortened with ``...`` beyond 40 characters."""
    if len(token) > _MAX_SHOWN_TOKEN:
        return repr(token[: _MAX_SHOWN_TOKEN - 3]) + "..."
    return repr(token)


class ExpressionError(ModelInputError):
    """One-line, human-readable message naming where the expression came from,
    the offending token and its column.

    ``str(error)`` is the full message,
    ``"<where>: <reason> at column <column> in '<text>'"`` (the parts that are
    unknown are left out).  The parts are also available as attributes.

    Parameters
    ----------
    reason : str
        What is wrong, usually naming the offending token, e.g.
        ``"unknown symbol 'Kpxx'"``.
    where : str, optional
        Location prefix, e.g. ``"paper.toml: element 'F_xf', field 'stiffness'"``.
    text : str or None, optional
        The expression text the error refers to.
    column : int or None, optional
        1-based column of the offending token in `text`.
    token : str or None, optional
        The offending token's text.

    Attributes
    ----------
    reason : str
    where : str
    text : str or None
    column : int or None
    token : str or None
    """

    def __init__(
        self,
        reason: str,
        *,
        where: str = "",
        text: str | None = None,
        column: int | None = None,
        token: str | None = None,
    ) -> None:
        self.reason: str = _one_line(reason)
        self.where: str = _one_line(where)
        self.text: str | None = text
        self.column: int | None = column
        self.token: str | None = token
        message = self.reason
        if column is not None:
            message += f" at column {column}"
        if text is not None:
            message += f" in {_show_text(text)}"
        if self.where:
            message = f"{self.where}: {message}"
        super().__init__(message)


# ---------------------------------------------------------------------------
# Default functions and arity handling
# ---------------------------------------------------------------------------

DEFAULT_FUNCTIONS: Mapping[str, Callable[..., sympy.Expr]] = MappingProxyType(
    {
        "sin": sympy.sin,
        "cos": sympy.cos,
        "tan": sympy.tan,
        "asin": sympy.asin,
        "acos": sympy.acos,
        "atan": sympy.atan,
        "atan2": sympy.atan2,
        "sinh": sympy.sinh,
        "cosh": sympy.cosh,
        "tanh": sympy.tanh,
        "exp": sympy.exp,
        "log": sympy.log,
        "sqrt": sympy.sqrt,
        "abs": sympy.Abs,
        "sign": sympy.sign,
        "min": sympy.Min,
        "max": sympy.Max,
    }
)
"""Functions callable from expressions when no ``functions`` mapping is given.

``sin cos tan asin acos atan sinh cosh tanh exp sqrt abs sign`` take one
argument, ``atan2(y, x)`` takes two, ``log(x)`` is the natural logarithm and
``log(x, b)`` the logarithm to base ``b``; ``min`` and ``max`` take one or
more arguments (``sympy.Min`` / ``sympy.Max``).  The mapping is read-only;
build a new ``dict`` from it to add or remove functions.
"""

# (minimum, maximum) positional arguments; ``None`` means unbounded.
_Arity = tuple[int, int | None]
_KNOWN_ARITY: dict[object, _Arity] = {
    sympy.sqrt: (1, 1),  # sqrt(arg, evaluate=None): never pass `evaluate`
    sympy.log: (1, 2),
    sympy.Min: (1, None),
    sympy.Max: (1, None),
}


def _arity_check(func: Callable[..., object], nargs: int) -> str | None:
    """Check whether `func` accepts `nargs` positional arguments.

    Parameters
    ----------
    func : callable
        The function that is about to be called.
    nargs : int
        Number of arguments in the call.

    Returns
    -------
    str or None
        ``None`` if the call is acceptable (or cannot be checked), otherwise
        a description such as ``"takes 2 arguments"``.
    """
    try:
        arity = _KNOWN_ARITY.get(func)
    except TypeError:  # unhashable callable
        arity = None
    if arity is None and isinstance(func, sympy.FunctionClass):
        allowed = func.nargs
        if isinstance(allowed, sympy.FiniteSet):
            counts = sorted(int(n) for n in allowed)
            if nargs in counts:
                return None
            return "takes " + " or ".join(str(n) for n in counts) + (" argument" if counts == [1] else " arguments")
        return None
    if arity is None:
        try:
            signature = inspect.signature(func)
        except (TypeError, ValueError):
            return None
        minimum = 0
        maximum: int | None = 0
        for parameter in signature.parameters.values():
            if parameter.kind in (
                inspect.Parameter.POSITIONAL_ONLY,
                inspect.Parameter.POSITIONAL_OR_KEYWORD,
            ):
                if maximum is not None:
                    maximum += 1
                if parameter.default is inspect.Parameter.empty:
                    minimum += 1
            elif parameter.kind is inspect.Parameter.VAR_POSITIONAL:
                maximum = None
        arity = (minimum, maximum)
    minimum, maximum = arity
    if nargs >= minimum and (maximum is None or nargs <= maximum):
        return None
    if maximum is None:
        return f"takes at least {minimum} argument" + ("" if minimum == 1 else "s")
    if minimum == maximum:
        return f"takes {minimum} argument" + ("" if minimum == 1 else "s")
    joiner = "or" if maximum == minimum + 1 else "to"
    return f"takes {minimum} {joiner} {maximum} arguments"


# ---------------------------------------------------------------------------
# Tokenizer
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class _Token:
    """One token.

    Attributes
    ----------
    kind : str
        ``"number"``, ``"name"``, ``"op"``, ``"lparen"``, ``"rparen"``,
        ``"comma"`` or ``"end"``.
    text : str
        Normalised token text (``"^"`` for both ``^`` and ``**``).
    column : int
        1-based column of the first character.
    lexeme : str
        The characters exactly as written (``"**"`` for the power synonym).
    """

    kind: str
    text: str
    column: int
    lexeme: str


def _describe(token: _Token) -> str:
    """A token for an error message, e.g. ``"identifier 'x'"``, ``"operator '*'"`` or ``"end of expression"``."""
    if token.kind == "end":
        return "end of expression"
    label = {
        "number": "number",
        "name": "identifier",
        "op": "operator",
        "lparen": "",
        "rparen": "",
        "comma": "",
    }[token.kind]
    return f"{label} {_quote(token.lexeme)}" if label else repr(token.lexeme)


def _tokenize(text: str, where: str) -> list[_Token]:
    """Split expression text into tokens.

    Parameters
    ----------
    text : str
        The expression text.
    where : str
        Location prefix for error messages.

    Returns
    -------
    list of _Token
        The tokens, always ending with an ``"end"`` token.

    Raises
    ------
    ExpressionError
        On any character that is not part of the grammar, a text longer than
        ``MAX_LENGTH`` characters or more than ``MAX_TOKENS`` tokens.
    """
    if len(text) > MAX_LENGTH:
        raise ExpressionError(
            f"expression is longer than {MAX_LENGTH} characters ({len(text)})",
            where=where,
            text=text,
        )
    tokens: list[_Token] = []
    i = 0
    n = len(text)
    while i < n:
        char = text[i]
        column = i + 1
        if char in _WHITESPACE:
            i += 1
            continue
        if len(tokens) >= MAX_TOKENS:
            raise ExpressionError(
                f"expression has more than {MAX_TOKENS} tokens",
                where=where,
                text=text,
                column=column,
            )
        if char == "." and tokens and tokens[-1].kind in ("name", "rparen"):
            raise ExpressionError(
                "unexpected character '.' (attribute access is not allowed)",
                where=where,
                text=text,
                column=column,
                token=char,
            )
        match = _NUMBER_RE.match(text, i)
        if match is not None:
            end = match.end()
            if end < n and _NUMBER_TAIL_RE.match(text, end):
                tail = _NUMBER_TAIL_RE.match(text, i)
                assert tail is not None
                bad = tail.group()
                raise ExpressionError(
                    f"malformed number {_quote(bad)}",
                    where=where,
                    text=text,
                    column=column,
                    token=bad,
                )
            lexeme = match.group()
            tokens.append(_Token("number", lexeme, column, lexeme))
            i = end
            continue
        match = _NAME_RE.match(text, i)
        if match is not None:
            lexeme = match.group()
            tokens.append(_Token("name", lexeme, column, lexeme))
            i = match.end()
            continue
        if char == "*" and text.startswith("**", i):
            tokens.append(_Token("op", "^", column, "**"))
            i += 2
            continue
        if char == "/" and text.startswith("//", i):
            raise ExpressionError(
                "unsupported operator '//' (use '/')",
                where=where,
                text=text,
                column=column,
                token="//",
            )
        kind = _SINGLE_CHAR_TOKENS.get(char)
        if kind is not None:
            tokens.append(_Token(kind, char, column, char))
            i += 1
            continue
        reason = f"unexpected character {char!r}"
        if char == "[":
            reason += " (subscripts are not allowed)"
        elif char in "'\"":
            reason += " (strings are not allowed)"
        raise ExpressionError(reason, where=where, text=text, column=column, token=char)
    tokens.append(_Token("end", "", n + 1, ""))
    return tokens


# ---------------------------------------------------------------------------
# Syntax tree and parser
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class _Number:
    """A numeric literal."""

    token: _Token


@dataclass(frozen=True)
class _Name:
    """A symbol reference."""

    token: _Token


@dataclass(frozen=True)
class _Call:
    """A function call."""

    token: _Token
    args: tuple[_Node, ...]


@dataclass(frozen=True)
class _Unary:
    """A unary ``+`` or ``-``."""

    token: _Token
    operand: _Node


@dataclass(frozen=True)
class _Power:
    """``base ^ exponent``; `token` is the operator."""

    token: _Token
    base: _Node
    exponent: _Node


@dataclass(frozen=True)
class _Chain:
    """A flat left-associative chain ``first op1 x1 op2 x2 ...``.

    Used for both sums (``+``/``-``) and products (``*``/``/``) so that long
    chains do not produce deep trees.
    """

    first: _Node
    rest: tuple[tuple[_Token, _Node], ...]


_Node = _Number | _Name | _Call | _Unary | _Power | _Chain


class _Parser:
    """Recursive-descent parser producing a small syntax tree.

    Parameters
    ----------
    text : str
        The expression text.
    where : str
        Location prefix for error messages.
    """

    def __init__(self, text: str, where: str) -> None:
        self.text = text
        self.where = where
        self.tokens = _tokenize(text, where)
        self.pos = 0
        self.depth = 0

    # -- helpers -----------------------------------------------------------

    def _peek(self) -> _Token:
        return self.tokens[self.pos]

    def _advance(self) -> _Token:
        token = self.tokens[self.pos]
        if token.kind != "end":
            self.pos += 1
        return token

    def _error(self, reason: str, token: _Token) -> ExpressionError:
        return ExpressionError(
            reason,
            where=self.where,
            text=self.text,
            column=token.column,
            token=token.lexeme or None,
        )

    def _enter(self, token: _Token) -> None:
        self.depth += 1
        if self.depth > MAX_NESTING:
            raise self._error(f"expression is nested more than {MAX_NESTING} levels deep", token)

    def _leave(self) -> None:
        self.depth -= 1

    # -- grammar -------------------------------------------------------------

    def parse(self) -> _Node:
        """The syntax tree of the whole text (``ExpressionError`` on any syntax error)."""
        if self._peek().kind == "end":
            raise ExpressionError("empty expression", where=self.where, text=self.text)
        node = self._expression()
        token = self._peek()
        if token.kind != "end":
            if token.kind == "rparen":
                raise self._error("unmatched ')'", token)
            if token.kind == "comma":
                raise self._error("unexpected ',' outside a function call", token)
            raise self._error(f"unexpected {_describe(token)} (missing operator?)", token)
        return node

    def _chain(self, operators: str, operand: Callable[[], _Node]) -> _Node:
        first = operand()
        rest: list[tuple[_Token, _Node]] = []
        while self._peek().kind == "op" and self._peek().text in operators:
            operator = self._advance()
            rest.append((operator, operand()))
        return _Chain(first, tuple(rest)) if rest else first

    def _expression(self) -> _Node:
        return self._chain("+-", self._term)

    def _term(self) -> _Node:
        return self._chain("*/", self._unary)

    def _unary(self) -> _Node:
        token = self._peek()
        if token.kind == "op" and token.text in "+-":
            self._advance()
            self._enter(token)
            operand = self._unary()
            self._leave()
            return _Unary(token, operand)
        return self._power()

    def _power(self) -> _Node:
        base = self._primary()
        token = self._peek()
        if token.kind == "op" and token.text == "^":
            self._advance()
            self._enter(token)
            exponent = self._unary()
            self._leave()
            return _Power(token, base, exponent)
        return base

    def _primary(self) -> _Node:
        token = self._advance()
        if token.kind == "number":
            return _Number(token)
        if token.kind == "name":
            if token.text.startswith("__"):
                raise self._error(f"{_quote(token.text)} is not allowed", token)
            if self._peek().kind == "lparen":
                return self._call(token)
            return _Name(token)
        if token.kind == "lparen":
            self._enter(token)
            node = self._expression()
            closing = self._peek()
            if closing.kind != "rparen":
                if closing.kind == "end":
                    raise self._error("unclosed '('", token)
                raise self._error(f"expected ')' but found {_describe(closing)}", closing)
            self._advance()
            self._leave()
            return node
        if token.kind == "end":
            previous = self.tokens[self.pos - 1] if self.pos > 0 else None
            if previous is not None and previous.kind in ("op", "comma", "lparen"):
                raise self._error(f"missing operand after {_describe(previous)}", previous)
            raise self._error("unexpected end of expression", token)
        raise self._error(f"unexpected {_describe(token)}", token)

    def _call(self, name: _Token) -> _Node:
        opening = self._advance()  # "("
        self._enter(opening)
        args: list[_Node] = []
        if self._peek().kind != "rparen":
            args.append(self._expression())
            while self._peek().kind == "comma":
                self._advance()
                args.append(self._expression())
        closing = self._peek()
        if closing.kind != "rparen":
            if closing.kind == "end":
                raise self._error(f"unclosed '(' of call to {_quote(name.text)}", opening)
            raise self._error(f"expected ',' or ')' but found {_describe(closing)}", closing)
        self._advance()
        self._leave()
        return _Call(name, tuple(args))


# ---------------------------------------------------------------------------
# Evaluation of the syntax tree into SymPy
# ---------------------------------------------------------------------------


def _to_expr(value: object, what: str) -> sympy.Expr:
    """A symbol-table value or function result (SymPy expression, int or float) as a SymPy expression.

    Any other type is a programming error, not bad input: ``TypeError`` naming ``what``."""
    if isinstance(value, sympy.Expr):
        return value
    if isinstance(value, bool):
        raise TypeError(f"{what} is a bool, expected a sympy expression, int or float")
    if isinstance(value, int):
        return sympy.Integer(value)
    if isinstance(value, float):
        return sympy.Float(value)
    raise TypeError(f"{what} has type {type(value).__name__}, expected a sympy expression, int or float")


def _token_of(node: _Node) -> _Token:
    """The token an error about `node` points at."""
    if isinstance(node, _Chain):
        return node.rest[0][0]
    return node.token


_UNDEFINED = (sympy.nan, sympy.zoo, sympy.oo, -sympy.oo)


def short_text(value: sympy.Basic, width: int = _MAX_SHOWN_TOKEN) -> str:
    """A quoted one-line text of a SymPy expression for messages, made without evaluating it.

    ``str()`` of a SymPy sum orders its terms numerically, which evaluates
    constants: for an unevaluated ``exp(exp(exp(100)))`` that never ends.
    This renders the tree as it is and stops after `width` characters.

    Parameters
    ----------
    value : sympy.Basic
        Any SymPy object.
    width : int, optional
        Length after which the text is cut with ``...``.

    Returns
    -------
    str
        E.g. ``"'x**4096'"`` or ``"'exp(exp(exp(100)))'"``.

    Examples
    --------
    >>> import sympy
    >>> print(short_text(sympy.Symbol("x") ** 65))
    'x**65'
    """
    parts: list[str] = []
    size = 0

    def put(text: str) -> None:
        nonlocal size
        if size <= width:
            parts.append(text)
            size += len(text)

    def walk(node: sympy.Basic, top: bool) -> None:
        if size > width:
            return
        if isinstance(node, sympy.Rational):
            bits = max(abs(node.p).bit_length(), node.q.bit_length())
            text = str(node) if bits <= 4 * _DOUBLE_BITS else f"<number of {bits} bits>"
            put(text if top or node.q == 1 else f"({text})")
        elif not node.args:
            put(str(node))
        elif isinstance(node, sympy.Add | sympy.Mul | sympy.Pow):
            operator = {sympy.Add: " + ", sympy.Mul: "*", sympy.Pow: "**"}[type(node)]
            if not top:
                put("(")
            for i, arg in enumerate(node.args):
                if i:
                    put(operator)
                walk(arg, False)
            if not top:
                put(")")
        else:
            put(type(node).__name__ + "(")
            for i, arg in enumerate(node.args):
                if i:
                    put(", ")
                walk(arg, True)
            put(")")

    walk(value, True)
    text = "".join(parts)
    return repr(text) if len(text) <= width else repr(text[: width - 3]) + "..."


def _number_problem(value: sympy.Basic) -> str | None:
    """Why a SymPy number does not fit a double, e.g. ``"number 2^2000... is too large for a double"``; else None."""
    if value in _UNDEFINED:
        return f"expression evaluates to an undefined value ({value})"
    if isinstance(value, sympy.Rational):
        bits = max(abs(value.p).bit_length(), value.q.bit_length())
        shown = short_text(value) if bits <= 4 * _DOUBLE_BITS else f"of {bits} bits"
        if abs(value.p).bit_length() > _DOUBLE_BITS:
            return f"number {shown} is too large for a double"
        if value.q.bit_length() > _DOUBLE_BITS:
            return f"number {shown} is too small for a double (it would be 0)"
    elif isinstance(value, sympy.Float):
        number = float(value)
        if not math.isfinite(number) or abs(number) > _DOUBLE_MAX:
            return f"number {short_text(value)} is too large for a double"
    elif value is sympy.I:
        return "expression has the imaginary unit I (values must be real)"
    return None


def _power_problem(value: sympy.Basic) -> str | None:
    """Why a power of a variable is too large, e.g. ``"power 'x**4096' has exponent 4096 (limit 64)"``; else None."""
    if isinstance(value, sympy.Pow):
        base, exponent = value.args
        if isinstance(exponent, sympy.Rational) and abs(exponent.p) > MAX_EXPONENT and base.free_symbols:
            return f"power {short_text(value)} has exponent {exponent} (limit {MAX_EXPONENT})"
    return None


def _exact_bits(value: sympy.Basic) -> float | None:
    """Estimated bits of the exact rationals SymPy makes when it evaluates a constant.

    An unevaluated ``Pow(1/2, 10**9)`` has a tiny float value but an exact
    value of a billion bits; sums and products of rationals add their sizes.

    Parameters
    ----------
    value : sympy.Basic
        A constant expression.

    Returns
    -------
    float or None
        The estimate for `value` (0 for what stays symbolic or is a float),
        or ``None`` if it, or a part of it, needs more than 1024 bits.
    """
    if isinstance(value, sympy.Rational):
        bits: float = max(abs(value.p).bit_length(), value.q.bit_length())
    elif isinstance(value, sympy.Add | sympy.Mul):
        parts = [_exact_bits(arg) for arg in value.args]
        if any(part is None for part in parts):
            return None
        bits = math.fsum(parts)  # type: ignore[arg-type]
    elif isinstance(value, sympy.Pow):
        base, exponent = value.args
        inner = _exact_bits(base)
        if inner is None:
            return None
        trivial = isinstance(base, sympy.Rational) and base in (0, 1, -1)
        if isinstance(exponent, sympy.Rational) and not trivial:
            bits = abs(exponent.p) / exponent.q * inner
        else:
            bits = inner if _exact_bits(exponent) is not None else math.inf
    else:
        if any(_exact_bits(arg) is None for arg in value.args):
            return None
        bits = 0.0
    return None if bits > _DOUBLE_BITS else bits


class _NoValue(Exception):
    """A symbol without a value or a construct :func:`numeric_value` cannot evaluate."""


_FLOAT_FUNCTIONS: dict[type, Callable[..., float]] = {
    sympy.sin: math.sin,
    sympy.cos: math.cos,
    sympy.tan: math.tan,
    sympy.asin: math.asin,
    sympy.acos: math.acos,
    sympy.atan: math.atan,
    sympy.atan2: math.atan2,
    sympy.sinh: math.sinh,
    sympy.cosh: math.cosh,
    sympy.tanh: math.tanh,
    sympy.exp: math.exp,
    sympy.log: math.log,
    sympy.Abs: abs,
    sympy.sign: lambda v: math.copysign(1.0, v) if v != 0 else v,
    sympy.Min: min,
    sympy.Max: max,
}


def _float_of(value: sympy.Basic, values: Mapping[sympy.Symbol, float]) -> float:
    """Float value of `value` by plain floating-point arithmetic (see :func:`numeric_value`)."""
    if isinstance(value, sympy.Symbol):
        if value in values:
            return float(values[value])
        raise _NoValue
    if value in (sympy.nan, sympy.zoo) or value is sympy.I:
        return math.nan
    if isinstance(value, sympy.Integer):
        return float(int(value))
    if isinstance(value, sympy.Rational):
        return value.p / value.q
    if isinstance(value, sympy.Number | sympy.NumberSymbol):
        return float(value)
    args = [_float_of(arg, values) for arg in value.args]
    if any(math.isnan(arg) for arg in args):
        return math.nan
    if isinstance(value, sympy.Add):
        return math.fsum(args)
    if isinstance(value, sympy.Mul):
        return math.prod(args)
    if isinstance(value, sympy.Pow):
        return math.pow(args[0], args[1])
    function = _FLOAT_FUNCTIONS.get(type(value))
    if function is None:
        raise _NoValue
    return float(function(*args))


def numeric_value(value: sympy.Basic, values: Mapping[sympy.Symbol, float] | None = None) -> float | None:
    """Value of a SymPy expression as a double, by plain floating-point arithmetic.

    SymPy's own numerical evaluation is not used: it would happily compute
    ``exp(exp(exp(10)))`` to the last digit.  Here every operation is a
    Python float operation, so the cost is one step per node.

    Parameters
    ----------
    value : sympy.Basic
        An expression of numbers, ``pi``, ``E``, ``+ * ^`` and the functions
        of :data:`DEFAULT_FUNCTIONS`.
    values : Mapping[sympy.Symbol, float] or None, optional
        Values of the symbols in `value`.

    Returns
    -------
    float or None
        The value; ``inf`` on overflow, ``nan`` for undefined or complex
        results (``sqrt(-1)``, ``log(0)``); ``None`` when a symbol has no
        value or a construct is not supported.

    Examples
    --------
    >>> import sympy
    >>> x = sympy.Symbol("x")
    >>> numeric_value(2*x + sympy.pi, {x: 1.0})
    5.141592653589793
    >>> numeric_value(sympy.exp(1000))
    inf
    """
    try:
        return _float_of(value, values or {})
    except OverflowError:
        return math.inf
    except (ValueError, ZeroDivisionError, TypeError):
        return math.nan
    except (_NoValue, RecursionError):
        return None


class _Evaluator:
    """Turn a syntax tree into a SymPy expression.

    Parameters
    ----------
    parser : _Parser
        The parser (for the text and error locations).
    symbols : Mapping[str, object]
        Declared symbols.
    functions : Mapping[str, Callable]
        Callable functions.
    """

    def __init__(
        self,
        parser: _Parser,
        symbols: Mapping[str, object],
        functions: Mapping[str, Callable[..., object]],
    ) -> None:
        self.parser = parser
        self.symbols = symbols
        self.functions = functions

    def evaluate(self, node: _Node) -> sympy.Expr:
        """The SymPy expression of one node of the syntax tree, checked."""
        result = self._evaluate(node)
        self._check_value(result, _token_of(node))
        return result

    def _evaluate(self, node: _Node) -> sympy.Expr:
        error = self.parser._error
        if isinstance(node, _Number):
            return self._number(node.token)
        if isinstance(node, _Name):
            name = node.token.text
            if name not in self.symbols:
                if name in self.functions:
                    raise error(
                        f"function {_quote(name)} must be called with arguments",
                        node.token,
                    )
                raise error(f"unknown symbol {_quote(name)}", node.token)
            return _to_expr(self.symbols[name], f"value of symbol {name!r}")
        if isinstance(node, _Unary):
            operand = self.evaluate(node.operand)
            return -operand if node.token.text == "-" else operand
        if isinstance(node, _Power):
            base = self.evaluate(node.base)
            exponent = self.evaluate(node.exponent)
            self._check_power(base, exponent, node.token)
            return self._guard(lambda: base**exponent, node.token)
        if isinstance(node, _Chain):
            return self._chain(node)
        return self._call(node)

    def _number(self, token: _Token) -> sympy.Expr:
        lexeme = token.text
        error = self.parser._error
        if any(c in lexeme for c in ".eE"):
            value = float(lexeme)
            if not math.isfinite(value):
                raise error(f"number {_quote(lexeme)} is too large for a double", token)
            if value == 0.0 and any(c in "123456789" for c in lexeme.split("e")[0].split("E")[0]):
                raise error(f"number {_quote(lexeme)} is too small for a double (it would be 0)", token)
            try:
                return sympy.Float(lexeme, 17)
            except (ValueError, ArithmeticError):
                raise error(f"invalid number {_quote(lexeme)} (too many digits)", token) from None
        digits = lexeme.lstrip("0")
        if len(digits) > 309 or (digits and int(digits).bit_length() > _DOUBLE_BITS):
            raise error(f"number {_quote(lexeme)} is too large for a double", token)
        return sympy.Integer(int(lexeme))

    def _chain(self, node: _Chain) -> sympy.Expr:
        first = self.evaluate(node.first)
        operator_kind = node.rest[0][0].text
        if operator_kind in "+-":
            terms = [first]
            for operator, operand in node.rest:
                value = self.evaluate(operand)
                terms.append(-value if operator.text == "-" else value)
            return self._guard(lambda: sympy.Add(*terms), node.rest[0][0])
        factors = [first]
        for operator, operand in node.rest:
            value = self.evaluate(operand)
            if operator.text == "/":
                if value.is_zero and value.is_number:
                    raise self.parser._error("division by zero", operator)
                factors.append(self._guard(lambda v=value: 1 / v, operator))
            else:
                factors.append(value)
        return self._guard(lambda: sympy.Mul(*factors), node.rest[0][0])

    def _call(self, node: _Call) -> sympy.Expr:
        token = node.token
        name = token.text
        func = self.functions.get(name)
        if func is None:
            raise self.parser._error(f"unknown function {_quote(name)}", token)
        problem = _arity_check(func, len(node.args))
        if problem is not None:
            raise self.parser._error(f"function {name!r} {problem}, got {len(node.args)}", token)
        args = [self.evaluate(arg) for arg in node.args]
        result = self._guard(lambda: func(*args), token, prefix=f"error in call to {name!r}: ")
        return _to_expr(result, f"result of function {name!r}")

    def _check_power(self, base: sympy.Expr, exponent: sympy.Expr, token: _Token) -> None:
        """Refuse exact powers that would take SymPy (or the C code) unbounded time or memory."""
        if not isinstance(exponent, sympy.Rational):
            return
        if base.free_symbols and abs(exponent.p) > MAX_EXPONENT:
            raise self.parser._error(
                f"exponent {exponent} is too large (limit {MAX_EXPONENT} for a power of a variable)",
                token,
            )
        if abs(exponent.p) > MAX_EXACT_EXPONENT:
            raise self.parser._error(
                f"exact exponent {exponent} is too large (limit {MAX_EXACT_EXPONENT})",
                token,
            )
        if isinstance(base, sympy.Rational) and base not in (0, 1, -1):
            bits = abs(exponent.p) * max(abs(base.p).bit_length(), abs(base.q).bit_length())
            if bits > MAX_EXACT_POWER_BITS:
                raise self.parser._error(f"exact power result is too large (about {bits} bits)", token)

    def _check_value(self, value: sympy.Expr, token: _Token) -> None:
        """Refuse a constant that is not a finite double and a combined power that is too large.

        Checked on every intermediate result, so that SymPy is never asked
        to build a gigantic number (``exp(exp(exp(10.0)))``) or power.
        """
        error = self.parser._error
        if value in _UNDEFINED:
            raise error(f"expression evaluates to an undefined value ({value})", token)
        if not value.free_symbols:
            problem = _number_problem(value)
            if problem is None and not value.is_Atom:
                number = numeric_value(value)
                if number is not None and not math.isfinite(number):
                    problem = f"value {short_text(value)} is not a finite real number"
            if problem is not None:
                raise error(problem, token)
            return
        for factor in value.args if isinstance(value, sympy.Mul) else (value,):
            problem = _power_problem(factor)
            if problem is not None:
                raise error(problem, token)

    def _guard(self, compute: Callable[[], object], token: _Token, prefix: str = "") -> sympy.Expr:
        """Run a SymPy operation, turning its failures into ExpressionError."""
        try:
            result = compute()
        except (ValueError, TypeError, ArithmeticError) as exc:
            reason = prefix + (str(exc) or type(exc).__name__)
            raise self.parser._error(reason, token) from None
        return result  # type: ignore[return-value]


# ---------------------------------------------------------------------------
# Public API
# ---------------------------------------------------------------------------


def _parse_tree(text: object, where: str) -> tuple[_Parser, _Node]:
    """Tokenize and parse ``text`` (no symbol-table checks): the parser, for error reporting, and the tree."""
    if not isinstance(text, str):
        raise ExpressionError(
            f"expression must be a string, got {type(text).__name__} " + reprlib.repr(text),
            where=where,
        )
    try:
        parser = _Parser(text, where)
        return parser, parser.parse()
    except RecursionError:  # backstop; MAX_NESTING normally prevents this
        raise ExpressionError("expression is too deeply nested", where=where, text=text) from None


def parse_expression(
    text: str,
    symbols: Mapping[str, object],
    *,
    functions: Mapping[str, Callable[..., sympy.Expr]] | None = None,
    where: str = "",
) -> sympy.Expr:
    """Parse restricted-grammar expression text into a SymPy expression.

    Nothing in `text` is ever executed: the text is tokenized and parsed by
    hand and only the grammar described in the module docstring is accepted.

    Parameters
    ----------
    text : str
        The expression, e.g. ``"2*k_px*b^2"``.
    symbols : Mapping[str, object]
        Declared identifiers.  Each value is substituted for its name and may
        be a ``sympy.Symbol``, any ``sympy.Expr``, an ``int`` (becomes
        ``sympy.Integer``) or a ``float`` (becomes ``sympy.Float``).
        Identifiers starting with ``__`` are rejected even if present here.
    functions : Mapping[str, Callable] or None, optional
        Functions that may be called, name -> callable taking and returning
        SymPy expressions.  ``None`` (default) means :data:`DEFAULT_FUNCTIONS`.
        Passing a mapping *replaces* the defaults; use
        ``{**DEFAULT_FUNCTIONS, "f": f}`` to extend them.  The argument count
        is checked via ``nargs`` for SymPy function classes and via
        :func:`inspect.signature` for plain Python callables.
    where : str, optional
        Location prefix put at the start of every error message, e.g.
        ``"modelgen/vehicles/paper.toml: element 'primary_x', field 'stiffness'"``.

    Returns
    -------
    sympy.Expr
        The expression.

    Raises
    ------
    ExpressionError
        If the text is not a string, is not valid in the grammar, uses an
        undeclared symbol or function, calls a function with the wrong number
        of arguments, divides by an exact zero, requests an excessively large
        exact power, nests too deeply, evaluates to ``zoo``/``nan``, or
        breaks one of the limits listed in the module docstring (length,
        tokens, number range, exponent of a variable, constants that are not
        finite doubles, nodes and depth of the result).
    TypeError
        If a value in `symbols`, or a function's result, is not a SymPy
        expression, ``int`` or ``float`` (a programming error).

    Examples
    --------
    >>> import sympy
    >>> x = sympy.Symbol("x")
    >>> parse_expression("2^3^2 - x^-1", {"x": x})
    512 - 1/x
    >>> parse_expression("k*x", {"x": x, "k": 3})
    3*x
    """
    parser, tree = _parse_tree(text, where)
    table = DEFAULT_FUNCTIONS if functions is None else functions
    try:
        result = _Evaluator(parser, symbols, table).evaluate(tree)
    except RecursionError:  # backstop; MAX_NESTING normally prevents this
        raise ExpressionError("expression is too deeply nested", where=where, text=text) from None
    if result.has(sympy.zoo, sympy.nan):
        raise ExpressionError(
            f"expression evaluates to an undefined value ({short_text(result)})",
            where=where,
            text=text,
        )
    check_expression(result, where=where, text=text)
    return result


def check_expression(value: sympy.Basic, *, where: str = "", text: str | None = None) -> None:
    """Check a SymPy expression against the limits of the grammar.

    Used on every result of :func:`parse_expression` and on SymPy
    expressions that do not come from text (``build_ode``).

    Parameters
    ----------
    value : sympy.Basic
        The expression.
    where : str, optional
        Location prefix for error messages.
    text : str or None, optional
        The text the expression was parsed from, if any (shown in messages).

    Raises
    ------
    ExpressionError
        If the tree has more than ``MAX_NODES`` nodes or is deeper than
        ``MAX_TREE_DEPTH``; its derivative (for the Jacobian) could have more
        than ``MAX_DERIVATIVE_NODES`` nodes (a product of hundreds of
        variable factors); a power of a variable has an exact exponent whose
        numerator exceeds ``MAX_EXPONENT``; a number or constant
        subexpression is not a finite real double (``zoo``, ``nan``, ``oo``,
        ``I``, ``exp(1000)``, ``2^2000``, an unevaluated power whose exact
        value needs more than 1024 bits); an integer does not fit the
        generated C code (above ``2^63 - 1``).

    Examples
    --------
    >>> import sympy
    >>> check_expression(sympy.Symbol("x") ** 2)
    >>> try:
    ...     check_expression(sympy.Symbol("x") ** 100)
    ... except ExpressionError as error:
    ...     print(error)
    power 'x**100' has exponent 100 (limit 64)
    """
    count = 0

    def fail(reason: str) -> ExpressionError:
        return ExpressionError(reason, where=where, text=text)

    def constant_problem(node: sympy.Basic) -> str | None:
        number = numeric_value(node)
        if number is not None and not math.isfinite(number):
            return f"value {short_text(node)} is not a finite real number"
        if _exact_bits(node) is None:
            return f"exact value of {short_text(node)} needs more than {_DOUBLE_BITS} bits (it does not fit a double)"
        return None

    def walk(node: sympy.Basic, depth: int) -> tuple[bool, int, int]:
        """Check `node` and below.

        Returns whether it is constant, its number of nodes and an upper
        bound of the nodes of its derivative with respect to any symbol.
        """
        nonlocal count
        count += 1
        if count > MAX_NODES:
            raise fail(f"expression has more than {MAX_NODES} nodes")
        if depth > MAX_TREE_DEPTH:
            raise fail(f"expression tree is deeper than {MAX_TREE_DEPTH} levels")
        if isinstance(node, sympy.Symbol):
            return False, 1, 1
        problem = _number_problem(node)
        if problem is not None:
            raise fail(problem)
        if isinstance(node, sympy.Integer) and abs(node.p) > _C_INTEGER_MAX:
            raise fail(
                f"integer {short_text(node)} is too large for the generated C code (above 2^63 - 1; write it with "
                "a decimal point or as a power of a float, e.g. 2.0^100)"
            )
        if not node.args:
            return True, 1, 1
        parts = [walk(arg, depth + 1) for arg in node.args]
        size = 1 + sum(part[1] for part in parts)
        if all(part[0] for part in parts):
            return True, size, 1
        problem = _power_problem(node)
        for arg, (is_constant, _, _) in zip(node.args, parts):
            if problem is None and is_constant and not arg.is_Atom:
                problem = constant_problem(arg)
        if problem is not None:
            raise fail(problem)
        varying = [part for part in parts if not part[0]]
        if isinstance(node, sympy.Add):
            derivative = sum(part[2] for part in varying)
        elif isinstance(node, sympy.Mul):  # product rule: one product per varying factor
            derivative = sum(part[2] + size for part in varying)
        else:  # chain rule: the function (or power) again, times the derivatives of its arguments
            derivative = 2 * size + sum(part[2] for part in varying)
        if derivative > MAX_DERIVATIVE_NODES:
            raise fail(
                f"expression is too large to differentiate (its derivative could have {derivative} nodes, limit "
                f"{MAX_DERIVATIVE_NODES}; a product of many variable factors?)"
            )
        return False, size, derivative

    constant = walk(value, 0)[0]
    if constant and not value.is_Atom:
        problem = constant_problem(value)
        if problem is not None:
            raise fail(problem)


def free_names(text: str, *, where: str = "") -> set[str]:
    """Identifiers used as symbols in `text` (function names excluded).

    The text is tokenized and parsed, but no symbol or function table is
    consulted, so this can validate a spec before any symbols exist.
    Function names are not checked and arities are not checked; a function
    name used without parentheses (``sin + 1``) counts as a symbol name.

    Parameters
    ----------
    text : str
        The expression text.
    where : str, optional
        Location prefix for error messages.

    Returns
    -------
    set of str
        The identifiers that :func:`parse_expression` would look up in its
        ``symbols`` mapping.

    Raises
    ------
    ExpressionError
        On syntax errors, including identifiers starting with ``__``, and
        texts beyond ``MAX_LENGTH``, ``MAX_TOKENS`` or ``MAX_NESTING``.

    Examples
    --------
    >>> sorted(free_names("k*sin(omega*t) + k"))
    ['k', 'omega', 't']
    """
    _, tree = _parse_tree(text, where)
    names: set[str] = set()
    stack: list[_Node] = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, _Name):
            names.add(node.token.text)
        elif isinstance(node, _Call):
            stack.extend(node.args)
        elif isinstance(node, _Unary):
            stack.append(node.operand)
        elif isinstance(node, _Power):
            stack.extend((node.base, node.exponent))
        elif isinstance(node, _Chain):
            stack.append(node.first)
            stack.extend(operand for _, operand in node.rest)
    return names
