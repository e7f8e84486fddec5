"""build_ode: any explicit system compiles, matches NumPy, is cached, and never runs input."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import modelgen
from modelgen.expr import ExpressionError

LORENZ = ["sigma*(y - x)", "x*(rho - z) - y", "x*y - beta*z"]
PARAMS = {"sigma": 10.0, "rho": 28.0, "beta": 8.0 / 3.0}


def lorenz_numpy(x: np.ndarray, sigma: float, rho: float, beta: float) -> np.ndarray:
    return np.array([sigma * (x[1] - x[0]), x[0] * (rho - x[2]) - x[1], x[0] * x[1] - beta * x[2]])


def lorenz_jacobian(x: np.ndarray, sigma: float, rho: float, beta: float) -> np.ndarray:
    return np.array([[-sigma, sigma, 0.0], [rho - x[2], -1.0, -x[0]], [x[1], x[0], -beta]])


def test_lorenz_matches_an_independent_numpy_rhs(build_cache):
    model = modelgen.build_ode("lorenz", ["x", "y", "z"], LORENZ, PARAMS)
    assert model.state_names == ["x", "y", "z"]
    assert model.param_names == ["sigma", "rho", "beta"]
    rng = np.random.default_rng(0)
    for _ in range(20):
        x = rng.normal(scale=10.0, size=3)
        np.testing.assert_allclose(model.rhs(0.0, x), lorenz_numpy(x, **PARAMS), rtol=1e-14, atol=1e-12)
        np.testing.assert_allclose(model.jacobian(0.0, x), lorenz_jacobian(x, **PARAMS), rtol=1e-14)
    x = np.array([1.0, 2.0, 3.0])
    np.testing.assert_allclose(model.with_params(rho=99.0).rhs(0.0, x), lorenz_numpy(x, 10.0, 99.0, 8.0 / 3.0),
                               rtol=1e-14)
    np.testing.assert_allclose(model.rhs(0.0, x, p={"rho": 99.0}), lorenz_numpy(x, 10.0, 99.0, 8.0 / 3.0),
                               rtol=1e-14)
    np.testing.assert_allclose(model.rhs(0.0, x), lorenz_numpy(x, **PARAMS), rtol=1e-14)  # unchanged


def test_sympy_expressions_and_time_dependence(build_cache):
    t, q, v, w = sp.symbols("t q v w", real=True)
    model = modelgen.build_ode("forced", ["q", "v"], [v, -(w**2) * q + sp.cos(3 * t)], ["w"])
    model = model.with_params(w=2.0)
    np.testing.assert_allclose(model.rhs(0.5, np.array([0.1, 0.2])), [0.2, -0.4 + np.cos(1.5)], rtol=1e-15)


def test_rk4_loop_is_fourth_order_on_a_known_solution(build_cache):
    model = modelgen.build_ode("oscillator", ["q", "v"], ["v", "-w^2*q"], {"w": 2.0})
    errs = []
    for n in (100, 200):
        t, x, taken = model.core.rk4(0.0, np.array([1.0, 0.0]), 1.0 / n, n, n, p=model.p)
        assert taken == n
        errs.append(abs(x[-1, 0] - np.cos(2.0)))
    assert 14 < errs[0] / errs[1] < 18  # 2^4 = 16


def test_unchanged_system_is_not_recompiled_and_edited_one_is(build_cache):
    from modelgen.build import _LOADED

    modelgen.build_ode("cache_probe", ["x"], ["-a*x"], {"a": 1.0})
    before = {p for p in build_cache.iterdir()}
    _LOADED.clear()  # a new process would find the same cache directory
    import modelgen.build as build

    def no_compile(*args, **kwargs):
        raise AssertionError("an unchanged system was compiled again")

    real = build.compile_library
    build.compile_library = no_compile
    try:
        again = modelgen.build_ode("cache_probe", ["x"], ["-a*x"], {"a": 1.0})
    finally:
        build.compile_library = real
    assert {p for p in build_cache.iterdir()} == before
    edited = modelgen.build_ode("cache_probe", ["x"], ["-a*x^3"], {"a": 1.0})
    assert len({p for p in build_cache.iterdir()} - before) == 1
    assert again.rhs(0.0, np.array([2.0]))[0] == -2.0
    assert edited.rhs(0.0, np.array([2.0]))[0] == -8.0


def test_code_injection_is_rejected_and_nothing_runs(build_cache, tmp_path):
    marker = tmp_path / "hacked"
    before = set(build_cache.iterdir())
    with pytest.raises(ExpressionError) as err:
        modelgen.build_ode("evil", ["x"], [f"__import__('os').system('touch {marker}')"], [])
    assert "build_ode 'evil': rhs of x" in str(err.value)
    assert "\n" not in str(err.value)
    assert not marker.exists()
    assert set(build_cache.iterdir()) == before


@pytest.mark.parametrize(
    "rhs, fragment",
    [("x.real", "unexpected"), ("y + 1", "unknown symbol 'y'"), ("open(1)", "open"), ("x[0]", "unexpected")],
)
def test_bad_expressions_fail_with_one_line(build_cache, rhs, fragment):
    with pytest.raises(ExpressionError) as err:
        modelgen.build_ode("bad", ["x"], [rhs], [])
    assert fragment in str(err.value)
    assert "\n" not in str(err.value)


def test_bad_names_are_rejected(build_cache):
    with pytest.raises(ValueError, match="not a valid identifier"):
        modelgen.build_ode("bad name", ["x"], ["x"], [])
    with pytest.raises(ValueError, match="distinct"):
        modelgen.build_ode("dup", ["x"], ["x"], ["x"])
    with pytest.raises(ValueError, match="2 right-hand sides for 1 states"):
        modelgen.build_ode("count", ["x"], ["x", "x"], [])


def test_names_are_checked_whole_and_short(build_cache):
    with pytest.raises(ValueError, match=r"^build_ode: model name 'lorenz\\n' is not a valid identifier$"):
        modelgen.build_ode("lorenz\n", ["x"], ["x"], [])
    with pytest.raises(ValueError, match=r"^build_ode: model name 'a{36}\.\.\. is longer than 64 characters$"):
        modelgen.build_ode("a" * 300, ["x"], ["x"], [])
    with pytest.raises(ValueError, match=r"^build_ode 'm': state name 'x\\n' is not a valid identifier$"):
        modelgen.build_ode("m", ["x\n"], ["x"], [])
    with pytest.raises(ValueError, match="^build_ode 'm': state name 1 is not a string$"):
        modelgen.build_ode("m", [1], ["x"], [])
    with pytest.raises(ValueError, match="^build_ode 'm': time name 'time of day' is not a valid identifier$"):
        modelgen.build_ode("m", ["x"], ["x"], [], time="time of day")
    with pytest.raises(ValueError, match="^build_ode 'm': rhs must be a list, got str$"):
        modelgen.build_ode("m", ["x"], "x", [])
    with pytest.raises(ValueError, match="^build_ode 'm': default of parameter 'a' must be a finite number, got nan$"):
        modelgen.build_ode("m", ["x"], ["-a*x"], {"a": float("nan")})


@pytest.mark.parametrize(
    "rhs, fragment",
    [
        ("(x^10000)^10000", "exponent 10000 is too large (limit 64 for a power of a variable) at column 3"),
        ("(x^64)^64", "power 'x**4096' has exponent 4096 (limit 64)"),
        ("1e999999999*x", "number '1e999999999' is too large for a double at column 1"),
        ("*".join(["x"] * 200_001), "expression is longer than 10000 characters"),
        ("+".join(["1"] * 2600) + "*x", "expression has more than 5000 tokens"),
        ("(" * 65 + "x" + ")" * 65, "expression is nested more than 64 levels deep"),
        ("exp(exp(exp(10.0)))*x", "is too large for a double"),
        (sp.Symbol("x") ** 100, "power 'x**100' has exponent 100 (limit 64)"),
        (sp.Pow(sp.Symbol("x"), 10**8, evaluate=False), "exponent 100000000 (limit 64)"),
        (sp.Add(*sp.symbols("s0:12000")), "expression has more than 10000 nodes"),
        (sp.Function("f")(sp.Symbol("x")), "unsupported SymPy object f 'f(x)'"),
        (sp.Derivative(sp.Symbol("x") ** 2, sp.Symbol("x")), "unsupported SymPy object Derivative"),
        (sp.I * sp.Symbol("x"), "imaginary unit I"),
        (sp.oo * sp.Symbol("x"), "undefined value"),
        (sp.exp(sp.exp(sp.exp(100))) * sp.Symbol("x"), "value 'exp(exp(exp(100)))' is not a finite real number"),
        (sp.Float("1e400") * sp.Symbol("x"), "is too large for a double"),
        (True, "expected a string or a SymPy expression, got bool True"),
        ([1], "expected a string or a SymPy expression, got list"),
        (sp.Eq(sp.Symbol("x"), 1), "expected a string or a SymPy expression, got Equality"),
    ],
)
def test_limits_fail_with_one_line_before_compiling(build_cache, rhs, fragment):
    before = set(build_cache.iterdir())
    with pytest.raises(ExpressionError) as err:
        modelgen.build_ode("limits", ["x"], [rhs], [])
    message = str(err.value)
    assert message.startswith("build_ode 'limits': rhs of x: "), message
    assert fragment in message
    assert "\n" not in message
    assert set(build_cache.iterdir()) == before
