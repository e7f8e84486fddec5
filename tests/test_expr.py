"""Tests for modelgen.expr (safe restricted-grammar expression parser)."""

from __future__ import annotations

import builtins
import io
import math
import os
import subprocess
import tokenize
from collections.abc import Callable
from pathlib import Path

import pytest
import sympy

from modelgen import expr as expr_module
from modelgen.expr import (
    DEFAULT_FUNCTIONS,
    MAX_EXPONENT,
    MAX_LENGTH,
    MAX_NESTING,
    MAX_TOKENS,
    MAX_TREE_DEPTH,
    ExpressionError,
    check_expression,
    free_names,
    numeric_value,
    parse_expression,
)

a, b, c, x, y = sympy.symbols("a b c x y")
SYMBOLS: dict[str, object] = {"a": a, "b": b, "c": c, "x": x, "y": y}
WHERE = "paper.toml: element 'F_xf', field 'stiffness'"


def parse(text: str, **kwargs: object) -> sympy.Expr:
    """Parse `text` with the standard test symbol table."""
    return parse_expression(text, SYMBOLS, **kwargs)  # type: ignore[arg-type]


def error_of(text: str, symbols: dict[str, object] | None = None) -> ExpressionError:
    """Parse `text` with the WHERE prefix and return the ExpressionError raised."""
    table = SYMBOLS if symbols is None else symbols
    with pytest.raises(ExpressionError) as info:
        parse_expression(text, table, where=WHERE)
    return info.value


# ---------------------------------------------------------------------------
# Precedence and associativity
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("a - b - c", (a - b) - c),
        ("a/b/c", a / (b * c)),
        ("a - b + c", a - b + c),
        ("a + b*c", a + b * c),
        ("(a + b)*c", (a + b) * c),
        ("a*b^2", a * b**2),
        ("a/b*c", a * c / b),
        ("-x^2", -(x**2)),
        ("-x**2", -(x**2)),
        ("x^-1", 1 / x),
        ("x^-y^2", x ** (-(y**2))),
        ("a^b^c", a ** (b**c)),
        ("(a^b)^c", (a**b) ** c),
        ("--x", x),
        ("+-+x", -x),
        ("a*-b", -a * b),
        ("2*x^2 - 3*x + 1", 2 * x**2 - 3 * x + 1),
    ],
)
def test_precedence_and_associativity(text: str, expected: sympy.Expr) -> None:
    assert parse(text) == expected


def test_subtraction_is_left_associative_numerically() -> None:
    assert parse("10 - 4 - 3") == 3  # (10-4)-3, not 10-(4-3) = 9
    assert parse("64/8/2") == 4  # (64/8)/2, not 64/(8/2) = 16


def test_power_is_right_associative() -> None:
    assert parse("2^3^2") == 512
    assert parse("2**3**2") == 512
    assert parse("(2^3)^2") == 64


def test_unary_minus_and_power() -> None:
    assert parse("-2^2") == -4
    assert parse("(-2)^2") == 4
    assert parse("2^-1") == sympy.Rational(1, 2)
    assert parse("2^-3^2") == sympy.Rational(1, 512)
    assert parse("2**-1") == sympy.Rational(1, 2)


def test_whitespace_is_ignored() -> None:
    assert parse(" \t a\n*\r\n( b +c ) ") == a * (b + c)


def test_exact_rational_arithmetic() -> None:
    assert parse("1/3 + 1/6") == sympy.Rational(1, 2)
    assert isinstance(parse("1/3"), sympy.Rational)


# ---------------------------------------------------------------------------
# Numbers
# ---------------------------------------------------------------------------


def test_integers_are_sympy_integers() -> None:
    value = parse("42")
    assert isinstance(value, sympy.Integer)
    assert value == 42
    big = parse("1234567890123456789")
    assert big == sympy.Integer(1234567890123456789)
    # beyond 2^63 - 1 the C printer would write a literal that the compiler truncates
    assert "too large for the generated C code" in str(error_of("123456789012345678901234567890"))


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("0.5", "0.5"),
        ("1.5e-3", "0.0015"),
        ("2E6", "2000000"),
        (".5", "0.5"),
        ("1.", "1"),
        ("3.25E+2", "325"),
        ("0.1", "0.1"),
    ],
)
def test_decimal_numbers_are_17_digit_floats(text: str, expected: str) -> None:
    value = parse(text)
    assert isinstance(value, sympy.Float)
    assert value == sympy.Float(expected, 17)
    assert value._prec == sympy.Float("1", 17)._prec


def test_decimal_built_from_text_not_binary_float() -> None:
    # 0.1 with 17 digits differs from the 53-bit binary double 0.1
    assert parse("0.1") == sympy.Float("0.1", 17)
    assert parse("0.1") != sympy.Float(0.1, 17)


@pytest.mark.parametrize("text", ["2x", "1.2.3", "1e", "1e+", "3_000"])
def test_malformed_numbers(text: str) -> None:
    err = error_of(text)
    assert "malformed number" in str(err)
    assert err.column == 1


# ---------------------------------------------------------------------------
# Symbols
# ---------------------------------------------------------------------------


def test_declared_symbol_int_substitution() -> None:
    assert parse_expression("k*x + 1", {"k": 3, "x": x}) == 3 * x + 1
    assert parse_expression("n^2", {"n": 7}) == 49


def test_declared_symbol_expression_substitution() -> None:
    result = parse_expression("2*e", {"e": a + b})
    assert result == 2 * a + 2 * b
    assert parse_expression("e^2", {"e": a + b}) == (a + b) ** 2
    # the substituted value acts as one operand (as if parenthesised)
    assert parse_expression("-e", {"e": a - b}) == b - a


def test_declared_symbol_float_substitution() -> None:
    assert parse_expression("g*m", {"g": 9.81, "m": 2}) == sympy.Float(9.81) * 2


def test_symbol_value_of_wrong_type_is_type_error() -> None:
    with pytest.raises(TypeError, match="'k'"):
        parse_expression("k", {"k": "x+1"})
    with pytest.raises(TypeError):
        parse_expression("k", {"k": True})


def test_unknown_symbol() -> None:
    err = error_of("Kpxx*2")
    assert str(err) == f"{WHERE}: unknown symbol 'Kpxx' at column 1 in 'Kpxx*2'"
    assert err.token == "Kpxx"
    assert err.column == 1


def test_unknown_symbol_column() -> None:
    err = error_of("x + unknown_symbol + 1")
    assert "unknown symbol 'unknown_symbol' at column 5" in str(err)


def test_python_keywords_are_plain_identifiers() -> None:
    lam = sympy.Symbol("lambda")
    assert parse_expression("2*lambda", {"lambda": lam}) == 2 * lam
    assert "unknown symbol 'lambda'" in str(error_of("lambda"))


# ---------------------------------------------------------------------------
# Functions
# ---------------------------------------------------------------------------


def test_default_function_set() -> None:
    assert set(DEFAULT_FUNCTIONS) == {
        "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh",
        "tanh", "exp", "log", "sqrt", "abs", "sign", "min", "max",
    }  # fmt: skip
    with pytest.raises(TypeError):
        DEFAULT_FUNCTIONS["eval"] = eval  # type: ignore[index]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("sin(x)", sympy.sin(x)),
        ("cos(x)^2 + sin(x)^2", sympy.cos(x) ** 2 + sympy.sin(x) ** 2),
        ("tan(x)", sympy.tan(x)),
        ("asin(x) + acos(x)", sympy.asin(x) + sympy.acos(x)),
        ("atan(x)", sympy.atan(x)),
        ("atan2(y, x)", sympy.atan2(y, x)),
        ("sinh(x)*cosh(x)/tanh(x)", sympy.sinh(x) * sympy.cosh(x) / sympy.tanh(x)),
        ("exp(-a*x)", sympy.exp(-a * x)),
        ("log(x)", sympy.log(x)),
        ("log(x, 10)", sympy.log(x, 10)),
        ("sqrt(x)", sympy.sqrt(x)),
        ("sqrt(16)", sympy.Integer(4)),
        ("abs(-x)", sympy.Abs(x)),
        ("sign(x)", sympy.sign(x)),
        ("min(a, b, c)", sympy.Min(a, b, c)),
        ("max(a, 2)", sympy.Max(a, 2)),
        ("sin(x)^2", sympy.sin(x) ** 2),
        ("-cos(x)^2", -(sympy.cos(x) ** 2)),
        ("sqrt(a^2 + b^2)", sympy.sqrt(a**2 + b**2)),
    ],
)
def test_function_calls(text: str, expected: sympy.Expr) -> None:
    assert parse(text) == expected


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("atan2(x)", "function 'atan2' takes 2 arguments, got 1"),
        ("atan2(x, y, a)", "function 'atan2' takes 2 arguments, got 3"),
        ("sin(x, y)", "function 'sin' takes 1 argument, got 2"),
        ("sin()", "function 'sin' takes 1 argument, got 0"),
        ("sqrt(x, y)", "function 'sqrt' takes 1 argument, got 2"),
        ("log(x, y, a)", "function 'log' takes 1 or 2 arguments, got 3"),
        ("min()", "function 'min' takes at least 1 argument, got 0"),
    ],
)
def test_arity_errors(text: str, fragment: str) -> None:
    err = error_of(text)
    message = str(err)
    assert message.startswith(WHERE + ": ")
    assert fragment in message
    assert "at column 1" in message


def test_arity_error_column_points_at_function_name() -> None:
    assert error_of("x + atan2(x)").column == 5


def test_custom_functions_replace_defaults() -> None:
    def double(arg: sympy.Expr) -> sympy.Expr:
        return 2 * arg

    funcs: dict[str, Callable[..., sympy.Expr]] = {"double": double}
    assert parse("double(x) + 1", functions=funcs) == 2 * x + 1
    with pytest.raises(ExpressionError, match="unknown function 'sin'"):
        parse("sin(x)", functions=funcs)
    with pytest.raises(ExpressionError, match="'double' takes 1 argument, got 2"):
        parse("double(x, y)", functions=funcs)
    extended = {**DEFAULT_FUNCTIONS, "double": double}
    assert parse("double(sin(x))", functions=extended) == 2 * sympy.sin(x)


def test_function_errors_become_expression_errors() -> None:
    def failing(arg: sympy.Expr) -> sympy.Expr:
        raise ValueError("domain error")

    with pytest.raises(ExpressionError, match="error in call to 'f': domain error"):
        parse("1 + f(x)", functions={"f": failing})


def test_unknown_function_and_function_without_call() -> None:
    assert "unknown function 'foo' at column 1" in str(error_of("foo(x)"))
    assert "function 'sin' must be called with arguments" in str(error_of("sin + 1"))
    # a declared *symbol* is not callable
    assert "unknown function 'x'" in str(error_of("x(1)"))


# ---------------------------------------------------------------------------
# Rejection of everything outside the grammar
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "token", "column"),
    [
        ("__import__('os').system('echo hacked')", "'", 12),
        ("a.b", ".", 2),
        ("x[0]", "[", 2),
        ("lambda: 1", ":", 7),
        ("x; y", ";", 2),
        ('open("f")', '"', 6),
        ("x = 1", "=", 3),
        ("x % 2", "%", 3),
        ("a @ b", "@", 3),
        ("x // 2", "//", 3),
        ("{x}", "{", 1),
        ("x.real", ".", 2),
        ("(x).conjugate()", ".", 4),
        ("x if y else a", "if", 3),
        ("a, b", ",", 2),
        ("x!", "!", 2),
        ("x & y", "&", 3),
        ("x < y", "<", 3),
        ("~x", "~", 1),
        ("`x`", "`", 1),
        ("2 3", "3", 3),
        ("x y", "y", 3),
        ("2(x)", "(", 2),
        ("x***2", "*", 4),
        ("x ^^ 2", "^", 4),
        ("αx", "α", 1),
    ],
)
def test_rejected_syntax_names_where_token_and_column(text: str, token: str, column: int) -> None:
    err = error_of(text)
    message = str(err)
    assert message.startswith(WHERE + ": ")
    assert repr(token) in message
    assert f"at column {column}" in message
    assert message.endswith(f"in {text!r}")
    assert "\n" not in message
    assert err.column == column
    assert err.token == token


def test_import_attack_message_is_exact() -> None:
    text = "__import__('os').system('ls')"
    assert str(error_of(text)) == (
        f'{WHERE}: unexpected character "\'" (strings are not allowed) at column 12 in "{text}"'
    )


def test_dunder_identifiers_are_always_rejected() -> None:
    evil = {"__import__": x, "__class__": y}
    err = error_of("__import__ + 1", evil)
    assert str(err) == f"{WHERE}: '__import__' is not allowed at column 1 in '__import__ + 1'"
    assert "'__class__' is not allowed at column 5" in str(error_of("x + __class__", evil))
    with pytest.raises(ExpressionError, match="'__import__' is not allowed"):
        parse_expression("__import__(x)", SYMBOLS, functions={"__import__": sympy.sin})
    with pytest.raises(ExpressionError, match="'__x' is not allowed"):
        free_names("__x + 1")


@pytest.mark.parametrize("text", ["", "   ", "\n\t"])
def test_empty_expression(text: str) -> None:
    message = str(error_of(text))
    assert message.startswith(WHERE + ": empty expression")


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("(x + 1", "unclosed '(' at column 1"),
        ("((x + 1)", "unclosed '(' at column 1"),
        ("sin(x", "unclosed '(' of call to 'sin' at column 4"),
        ("x + 1)", "unmatched ')' at column 6"),
        ("(x))", "unmatched ')' at column 4"),
        (")", "unexpected ')' at column 1"),
        ("()", "unexpected ')' at column 2"),
        ("(x + 1]", "unexpected character ']' at column 7"),
    ],
)
def test_unbalanced_parentheses(text: str, fragment: str) -> None:
    message = str(error_of(text))
    assert message.startswith(WHERE + ": ")
    assert fragment in message


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("x +", "missing operand after operator '+' at column 3"),
        ("x*", "missing operand after operator '*' at column 2"),
        ("x^", "missing operand after operator '^' at column 2"),
        ("x**", "missing operand after operator '**' at column 2"),
        ("-", "missing operand after operator '-' at column 1"),
        ("atan2(x,", "missing operand after ',' at column 8"),
        ("atan2(x,)", "unexpected ')' at column 9"),
        ("x * / y", "unexpected operator '/' at column 5"),
    ],
)
def test_trailing_and_doubled_operators(text: str, fragment: str) -> None:
    message = str(error_of(text))
    assert message.startswith(WHERE + ": ")
    assert fragment in message


def test_non_string_input_is_rejected() -> None:
    with pytest.raises(ExpressionError, match="expression must be a string, got float"):
        parse_expression(3.5, SYMBOLS, where=WHERE)  # type: ignore[arg-type]


def test_message_without_where_has_no_prefix() -> None:
    with pytest.raises(ExpressionError) as info:
        parse_expression("nope", {})
    assert str(info.value) == "unknown symbol 'nope' at column 1 in 'nope'"


def test_multiline_text_and_where_give_one_line_message() -> None:
    with pytest.raises(ExpressionError) as info:
        parse_expression("x +\n  nope", SYMBOLS, where="spec.toml:\nfield 'k'")
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("spec.toml: field 'k': unknown symbol 'nope' at column 7")


def test_expression_error_is_value_error() -> None:
    assert issubclass(ExpressionError, ValueError)


# ---------------------------------------------------------------------------
# Resource limits and undefined values
# ---------------------------------------------------------------------------


def test_division_by_exact_zero() -> None:
    err = error_of("x/(a - a)")
    assert "division by zero at column 2" in str(err)


def test_undefined_results_are_rejected() -> None:
    assert "undefined value" in str(error_of("log(0)"))
    assert "undefined value" in str(error_of("0^-1"))


def test_huge_exact_powers_are_rejected_quickly() -> None:
    assert "too large" in str(error_of("9^9^9"))
    assert "too large" in str(error_of("(2^5000)^5000"))
    assert parse("2^62") == 2**62
    assert float(parse("2.0^100")) == 2.0**100
    assert parse("2^-100") == sympy.Rational(1, 2**100)
    assert parse(f"x^{MAX_EXPONENT}") == x**MAX_EXPONENT


def test_deep_nesting_is_rejected() -> None:
    too_deep = "(" * (MAX_NESTING + 1) + "x" + ")" * (MAX_NESTING + 1)
    assert "nested" in str(error_of(too_deep))
    assert "nested" in str(error_of("-" * 4_000 + "x"))
    ok = "(" * (MAX_NESTING - 1) + "x" + ")" * (MAX_NESTING - 1)
    assert parse(ok) == x


def test_long_flat_chains_are_fine() -> None:
    assert parse(" + ".join(["x"] * 2000)) == 2000 * x
    assert parse("*".join(["x"] * MAX_EXPONENT)) == x**MAX_EXPONENT
    names = {f"v{i}": sympy.Symbol(f"v{i}") for i in range(300)}
    assert parse_expression("*".join(names), names) == sympy.Mul(*names.values())


def test_products_too_large_to_differentiate_are_rejected() -> None:
    names = {f"v{i}": sympy.Symbol(f"v{i}") for i in range(1000)}
    with pytest.raises(ExpressionError, match="too large to differentiate .* limit 100000; a product of many"):
        parse_expression("*".join(names), names)
    text = "*".join(f"sin({k}*x)" for k in range(1, 400))
    with pytest.raises(ExpressionError, match="too large to differentiate"):
        parse(text)
    assert parse("*".join(f"sin({k}*x)" for k in range(1, 100))).is_Mul


# ---------------------------------------------------------------------------
# Limits: each has its own one-line message
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("x + " * 2600 + "x", f"expression is longer than {MAX_LENGTH} characters (10401)"),
        ("+".join(["x"] * 2600), f"expression has more than {MAX_TOKENS} tokens at column 5001"),
        ("*".join(["x"] * 200_001), "expression is longer than"),
        ("(" * 65 + "x" + ")" * 65, f"nested more than {MAX_NESTING} levels"),
        ("(y^10000)^10000", "exponent 10000 is too large (limit 64 for a power of a variable) at column 3"),
        ("x^65", "exponent 65 is too large"),
        ("x^-65", "exponent -65 is too large"),
        ("x^(129/2)", "exponent 129/2 is too large"),
        ("(y^64)^64", "power 'y**4096' has exponent 4096 (limit 64) at column 7"),
        ("(x^8)^8*x", "power 'x**65' has exponent 65 (limit 64)"),
        ("*".join(["x"] * 65), "power 'x**65' has exponent 65"),
        ("(x^2*y)^40", "power 'x**80' has exponent 80"),
        ("1e999999999*y", "number '1e999999999' is too large for a double at column 1"),
        ("1e-999999999*y", "number '1e-999999999' is too small for a double (it would be 0)"),
        ("9" * 400 + "*x", "is too large for a double at column 1"),
        ("2^2000", "is too large for a double at column 2"),
        ("2^100*x", "integer '1267650600228229401496703205376' is too large for the generated C code (above 2^63 - 1"),
        ("1/3^700", "is too large for a double"),
        ("exp(1000)", "value 'exp(1000)' is not a finite real number at column 1"),
        ("exp(exp(exp(10.0)))*x", "is too large for a double at column 5"),
        ("exp(exp(exp(100)))", "value 'exp(exp(100))' is not a finite real number at column 5"),
        ("max(exp(exp(exp(100))), x)", "is not a finite real number"),
        ("1.5^10000", "is too large for a double"),
        ("sqrt(-1)*x", "imaginary unit I"),
        ("log(-2)", "is not a finite real number"),
        ("atan2(0, 0)", "undefined value"),
    ],
)
def test_limits_have_their_own_message(text: str, fragment: str) -> None:
    message = str(error_of(text))
    assert message.startswith(WHERE + ": ")
    assert fragment in message
    assert "\n" not in message


def test_limits_are_fast() -> None:
    import time

    start = time.perf_counter()
    for text in ["(y^10000)^10000", "exp(exp(exp(10.0)))", "9^9^9^9", "(2^5000)^5000", "-" * 9999 + "x"]:
        with pytest.raises(ExpressionError):
            parse(text)
    assert time.perf_counter() - start < 60.0  # a guard against a hang (the limits act at once: milliseconds)


def test_tiny_numbers_and_negative_exponents_of_numbers_are_fine() -> None:
    assert parse("0.0*x") == 0
    assert parse("1e-300*x") == sympy.Float("1e-300", 17) * x
    assert parse("2^-100") == sympy.Rational(1, 2**100)
    assert parse("tan(1e300)").is_Float


def test_numeric_value_uses_float_arithmetic() -> None:
    assert numeric_value(2 * x + sympy.pi, {x: 1.0}) == pytest.approx(2 + math.pi)
    assert numeric_value(sympy.exp(sympy.exp(sympy.exp(100)))) == math.inf
    assert math.isnan(numeric_value(sympy.sqrt(-x), {x: 1.0}))
    assert numeric_value(x + 1) is None
    assert numeric_value(sympy.Min(x, 3), {x: 5}) == 3.0
    assert numeric_value(sympy.sign(-x), {x: 2.0}) == -1.0


@pytest.mark.parametrize(
    ("value", "fragment"),
    [
        (x**65, "power 'x**65' has exponent 65 (limit 64)"),
        (sympy.Pow(x, 100000000, evaluate=False), "exponent 100000000"),
        (x + sympy.oo, "undefined value (oo)"),
        (x * sympy.I, "imaginary unit"),
        (x + sympy.exp(sympy.exp(sympy.exp(100))), "is not a finite real number"),
        (x + sympy.Float("1e400"), "too large for a double"),
        (sympy.Add(*sympy.symbols("s0:10001")), "more than 10000 nodes"),
        # unevaluated (SymPy itself would take minutes to evaluate or print the first one)
        (sympy.Add(sympy.Pow(sympy.Rational(1, 2), 10**9, evaluate=False), x, evaluate=False), "more than 1024 bits"),
        (
            sympy.Mul(
                sympy.Pow(sympy.Pow(sympy.Rational(1, 3), 600, evaluate=False), 2, evaluate=False), x, evaluate=False
            ),
            "needs more than 1024 bits",
        ),
        (sympy.Integer(2**20000) * x, "number of 20001 bits is too large for a double"),
        (sympy.Integer(2**64) * x, "integer '18446744073709551616' is too large for the generated C code"),
        (sympy.Mul(*sympy.symbols("m0:400")), "too large to differentiate"),
    ],
)
def test_check_expression_on_sympy_input(value: sympy.Expr, fragment: str) -> None:
    with pytest.raises(ExpressionError) as info:
        check_expression(value, where="build_ode 'm': rhs of x")
    message = str(info.value)
    assert message.startswith("build_ode 'm': rhs of x: ")
    assert fragment in message


def test_check_expression_depth() -> None:
    deep = x
    for _ in range(MAX_TREE_DEPTH + 1):
        deep = sympy.sin(deep)
    with pytest.raises(ExpressionError, match=f"deeper than {MAX_TREE_DEPTH} levels"):
        check_expression(deep)
    check_expression(sympy.sin(x) ** 2 + x**64 + sympy.exp(3))


# ---------------------------------------------------------------------------
# Nothing in the text is ever executed
# ---------------------------------------------------------------------------


ATTACKS = [
    "__import__('os').system('touch {marker}')",
    '__import__("os").system("touch {marker}")',
    "open('{marker}', 'w')",
    "exec(\"open('{marker}','w')\")",
    "eval(\"__import__('os').system('touch {marker}')\")",
    "x.__class__.__base__.__subclasses__()",
    "lambda: __import__('os').system('touch {marker}')",
    "(lambda: 1)()",
    "sin(x).__globals__",
    "__builtins__",
    "os.system('touch {marker}')",
    "subprocess.run(['touch', '{marker}'])",
]


@pytest.mark.parametrize("template", ATTACKS)
def test_nothing_is_executed(template: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    marker = tmp_path / "marker_expr_test"
    text = template.format(marker=marker)
    calls: list[str] = []
    real_import = builtins.__import__

    def spy_import(name: str, *args: object, **kwargs: object) -> object:
        calls.append(f"import {name}")
        return real_import(name, *args, **kwargs)  # type: ignore[arg-type]

    def fail(*args: object, **kwargs: object) -> None:
        calls.append("called")
        raise AssertionError("parser must not run anything")

    monkeypatch.setattr(os, "system", fail)
    monkeypatch.setattr(subprocess, "run", fail)
    monkeypatch.setattr(builtins, "eval", fail)
    monkeypatch.setattr(builtins, "exec", fail)
    monkeypatch.setattr(builtins, "open", fail)
    monkeypatch.setattr(builtins, "__import__", spy_import)
    with pytest.raises(ExpressionError):
        parse_expression(text, SYMBOLS, where=WHERE)
    with pytest.raises(ExpressionError):
        free_names(text)
    monkeypatch.undo()
    assert not marker.exists()
    assert "called" not in calls
    assert not any(call in ("import os", "import subprocess") for call in calls)


def test_marker_file_not_created(tmp_path: Path) -> None:
    marker = tmp_path / "marker_expr_test"
    with pytest.raises(ExpressionError):
        parse_expression(f"__import__('os').system('touch {marker}')", SYMBOLS)
    assert not marker.exists()


def test_module_does_not_use_dynamic_evaluation() -> None:
    source = Path(expr_module.__file__).read_text(encoding="utf-8")
    tokens = list(tokenize.generate_tokens(io.StringIO(source).readline))
    names = [tok.string for tok in tokens if tok.type == tokenize.NAME]
    forbidden = {"eval", "exec", "sympify", "parse_expr", "__import__", "lambdify"}
    assert forbidden.isdisjoint(names)
    for index, tok in enumerate(tokens):
        if tok.type == tokenize.NAME and tok.string == "compile":
            assert [t.string for t in tokens[index - 2 : index]] == ["re", "."]


# ---------------------------------------------------------------------------
# free_names
# ---------------------------------------------------------------------------


def test_free_names_excludes_function_names() -> None:
    assert free_names("m_c*g + atan2(y, x) - k*sin(omega*t)") == {
        "m_c", "g", "y", "x", "k", "omega", "t",
    }  # fmt: skip


def test_free_names_needs_no_symbol_table() -> None:
    assert free_names("Kpxx*2 + undeclared^2") == {"Kpxx", "undeclared"}
    assert free_names("unknown_fn(a) + 1") == {"a"}
    assert free_names("3.5*2") == set()


def test_free_names_bare_function_name_counts_as_name() -> None:
    assert free_names("sin + 1") == {"sin"}


@pytest.mark.parametrize("text", ["", "a.b", "x[0]", "(x", "x +", "x; y", "__import__('os')", "2x"])
def test_free_names_raises_on_syntax_errors(text: str) -> None:
    with pytest.raises(ExpressionError):
        free_names(text)


def test_free_names_where_prefix_and_limits() -> None:
    with pytest.raises(ExpressionError, match=r"^spec.toml: field 'x': unexpected character '\{'"):
        free_names("{side}", where="spec.toml: field 'x'")
    with pytest.raises(ExpressionError, match="longer than"):
        free_names("x" * (MAX_LENGTH + 1))


def test_free_names_matches_parse_requirements() -> None:
    text = "k_px*b^2/(2*m) + sqrt(g/l)"
    names = free_names(text)
    symbols = {name: sympy.Symbol(name) for name in names}
    result = parse_expression(text, symbols)
    assert {str(s) for s in result.free_symbols} == names
