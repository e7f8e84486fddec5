"""CompiledModel.dopri5: the adaptive Dormand-Prince 5(4) loop in rt.h.

Accuracy against known solutions (end point and dense output), event
location on the dense output, non-finite blow-ups, cost, argument checks.
"""

from __future__ import annotations

import numpy as np
import pytest

import modelgen

W = 2.0
PERIOD = 2 * np.pi / W
PHASE = 0.3  # q(t) = cos(W t + PHASE)
X0 = np.array([np.cos(PHASE), -W * np.sin(PHASE)])


def exact_oscillator(t: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(W * t + PHASE), -W * np.sin(W * t + PHASE)], axis=-1)


def crossings(kind: str, t_end: float) -> np.ndarray:
    """Exact times of q = 0: falling where W t + PHASE = pi/2 + 2 pi k, rising at 3 pi/2 + 2 pi k."""
    k = np.arange(-1, int(t_end / PERIOD) + 2)
    falling = (np.pi / 2 + 2 * np.pi * k - PHASE) / W
    rising = (3 * np.pi / 2 + 2 * np.pi * k - PHASE) / W
    t = {"falling": falling, "rising": rising, "both": np.concatenate([falling, rising])}[kind]
    t = np.sort(t)
    return t[(t > 0) & (t <= t_end)]


class _AtParameters:
    """``CompiledModel.dopri5`` of a model at its parameters (the compiled object holds none)."""

    def __init__(self, model) -> None:
        self.core, self.p = model.core, model.p

    def dopri5(self, *args, **kwargs):
        return self.core.dopri5(*args, p=self.p, **kwargs)


@pytest.fixture(scope="module")
def oscillator(build_cache):
    return _AtParameters(modelgen.build_ode("dp_oscillator", ["q", "v"], ["v", "-w^2*q"], {"w": W}))


@pytest.fixture(scope="module")
def decay(build_cache):
    return _AtParameters(modelgen.build_ode("dp_decay", ["x"], ["-a*x"], {"a": 1.5}))


@pytest.mark.parametrize("rtol", [1e-6, 1e-9, 1e-11])
def test_oscillator_meets_the_tolerance_at_the_end_and_on_the_dense_grid(oscillator, rtol):
    t_end = 10 * PERIOD
    r = oscillator.dopri5(0.0, X0, t_end, rtol=rtol, atol=1e-3 * rtol, out_dt=0.05)
    assert r["status"] == 0
    n_grid = int(np.floor(t_end / 0.05)) + 1
    assert r["t"].shape == (n_grid + 1,) and r["x"].shape == (n_grid + 1, 2)
    np.testing.assert_allclose(r["t"][:n_grid], 0.05 * np.arange(n_grid), rtol=0, atol=1e-12)
    assert r["t"][-1] == t_end
    scale = np.linalg.norm(X0)
    end_err = np.linalg.norm(r["x"][-1] - exact_oscillator(t_end)) / scale
    dense_err = np.max(np.linalg.norm(r["x"] - exact_oscillator(r["t"]), axis=1)) / scale
    assert end_err < 10 * rtol
    assert dense_err < 30 * rtol  # the continuous extension is of order 4
    assert r["rhs_calls"] == 2 + 6 * (r["steps"] + r["rejected"])  # initial f, h0 guess, FSAL


def test_linear_decay_error_is_below_and_follows_the_tolerance(decay):
    errs = []
    for rtol in (1e-6, 1e-9, 1e-11):
        r = decay.dopri5(0.0, [2.0], 5.0, rtol=rtol, atol=1e-20, out_dt=0.1)
        assert r["status"] == 0
        exact = 2.0 * np.exp(-1.5 * r["t"])
        end_err = abs(r["x"][-1, 0] / exact[-1] - 1)
        dense_err = np.max(np.abs(r["x"][:, 0] / exact - 1))
        assert end_err < 10 * rtol
        assert dense_err < 30 * rtol
        errs.append(end_err)
    assert errs[0] > errs[1] > errs[2]


def test_every_accepted_step_is_a_row_without_out_dt(oscillator):
    r = oscillator.dopri5(0.0, X0, 2 * PERIOD, rtol=1e-8)
    assert r["status"] == 0
    assert len(r["t"]) == r["steps"] + 1
    assert r["t"][0] == 0.0 and r["t"][-1] == 2 * PERIOD
    assert np.all(np.diff(r["t"]) > 0)
    np.testing.assert_array_equal(r["x"][0], X0)
    assert np.max(np.abs(r["x"] - exact_oscillator(r["t"]))) < 1e-7


@pytest.mark.parametrize(("direction", "kind", "v_sign"), [(-1, "falling", -1), (1, "rising", 1), (0, "both", 0)])
def test_events_are_located_on_the_dense_output(oscillator, direction, kind, v_sign):
    t_end = 10 * PERIOD
    r = oscillator.dopri5(0.0, X0, t_end, rtol=1e-10, atol=1e-12, events=[(0, 0.0, direction)])
    assert r["status"] == 0
    exact = crossings(kind, t_end)
    assert len(r["event_t"]) == len(exact) == (20 if kind == "both" else 10)
    assert np.max(np.abs(r["event_t"] - exact)) <= 1e-9 * PERIOD
    assert np.all(np.diff(r["event_t"]) > 0)
    assert np.all(r["event_index"] == 0)
    assert r["event_x"].shape == (len(exact), 2)
    assert np.max(np.abs(r["event_x"][:, 0])) < 1e-9
    v = r["event_x"][:, 1]
    if v_sign:
        assert np.all(np.sign(v) == v_sign)
    else:  # alternating, starting with the falling one (q(0) > 0)
        assert np.all(np.sign(v[::2]) == -1) and np.all(np.sign(v[1::2]) == 1)
    np.testing.assert_allclose(np.abs(v), W, rtol=1e-9)


def test_several_events_come_in_time_order_with_their_index(oscillator):
    # v = 0 at the extrema (t = (pi k - PHASE)/W), q = 0.5 between them
    r = oscillator.dopri5(0.0, X0, 3 * PERIOD, rtol=1e-10, atol=1e-12, events=[(1, 0.0, 0), (0, 0.5, 0)])
    t_v0 = (np.pi * np.arange(1, 7) - PHASE) / W
    up = (2 * np.pi * np.arange(0, 4) - np.pi / 3 - PHASE) / W
    down = (2 * np.pi * np.arange(0, 4) + np.pi / 3 - PHASE) / W
    t_q = np.concatenate([up, down])
    t_q = t_q[(t_q > 0) & (t_q <= 3 * PERIOD)]
    exact = np.concatenate([t_v0, t_q])
    which = np.concatenate([np.zeros(len(t_v0), int), np.ones(len(t_q), int)])
    order = np.argsort(exact)
    assert np.all(np.diff(r["event_t"]) > 0)
    np.testing.assert_array_equal(r["event_index"], which[order])
    assert np.max(np.abs(r["event_t"] - exact[order])) <= 1e-9 * PERIOD


def test_a_terminal_event_stops_at_the_first_crossing(oscillator):
    first = crossings("falling", PERIOD)[0]
    r = oscillator.dopri5(
        0.0, X0, 10 * PERIOD, rtol=1e-10, atol=1e-12, out_dt=0.1, events=[(0, 0.0, -1)], terminal=True
    )
    assert r["status"] == 4
    assert len(r["event_t"]) == 1
    assert abs(r["event_t"][0] - first) <= 1e-9 * PERIOD
    assert r["t"][-1] == r["event_t"][0]
    np.testing.assert_array_equal(r["x"][-1], r["event_x"][0])
    assert np.all(r["t"][:-1] < first) and np.all(np.diff(r["t"]) > 0)
    plain = oscillator.dopri5(0.0, X0, 10 * PERIOD, rtol=1e-10, atol=1e-12)
    assert r["rhs_calls"] < plain["rhs_calls"] / 5


def test_events_and_dense_output_cost_no_rhs_calls(oscillator):
    args = (0.0, X0, 10 * PERIOD)
    plain = oscillator.dopri5(*args, rtol=1e-9, atol=1e-12)
    with_events = oscillator.dopri5(*args, rtol=1e-9, atol=1e-12, events=[(0, 0.0, 0), (1, 0.5, 1)])
    dense = oscillator.dopri5(*args, rtol=1e-9, atol=1e-12, out_dt=0.01, events=[(0, 0.0, -1)])
    assert len(with_events["event_t"]) == 20 + 10
    assert with_events["rhs_calls"] <= 2 * plain["rhs_calls"]
    assert with_events["rhs_calls"] == plain["rhs_calls"] == dense["rhs_calls"]
    assert with_events["steps"] == plain["steps"] and with_events["rejected"] == plain["rejected"]
    np.testing.assert_array_equal(with_events["x"][-1], plain["x"][-1])


def test_blow_up_stops_with_a_finite_state_near_the_singularity(build_cache):
    model = modelgen.build_ode("dp_blowup", ["x"], ["x^2"], {}).core  # x = 1/(1 - t)
    for rtol in (1e-3, 1e-8):
        r = model.dopri5(0.0, [1.0], 2.0, rtol=rtol, atol=1e-10)
        assert r["status"] in (1, 2)
        t_last, x_last = r["t"][-1], r["x"][-1, 0]
        assert np.isfinite(x_last) and x_last > 1e6
        assert 1.0 - 1e-3 < t_last < 1.0 + 10 * rtol  # the numerical blow-up is within the tolerance of t = 1
        assert np.all(np.isfinite(r["x"]))
    # loosely, the step-size collapse happens strictly before t = 1
    assert model.dopri5(0.0, [1.0], 2.0, rtol=1e-3, atol=1e-10)["t"][-1] < 1.0


def test_leaving_the_domain_gives_status_1_and_the_last_finite_state(build_cache):
    # x' = -1 - sqrt(x) reaches x = 0 at t* = 2 (1 - ln 2); beyond, sqrt gives NaN
    model = modelgen.build_ode("dp_domain", ["x"], ["-1 - sqrt(x)"], {}).core
    r = model.dopri5(0.0, [1.0], 2.0, rtol=1e-9, atol=1e-12)
    assert r["status"] == 1
    assert np.all(np.isfinite(r["x"]))
    assert 0.0 <= r["x"][-1, 0] < 1e-8
    assert abs(r["t"][-1] - 2 * (1 - np.log(2))) < 1e-8
    nan = model.dopri5(0.0, [np.nan], 1.0)
    assert nan["status"] == 1 and nan["rhs_calls"] == 1 and len(nan["t"]) == 1


def test_max_steps_and_row_caps(oscillator):
    r = oscillator.dopri5(0.0, X0, 10 * PERIOD, max_steps=10)
    assert r["status"] == 3 and r["steps"] + r["rejected"] == 10
    assert r["t"][-1] < 10 * PERIOD
    capped = oscillator.dopri5(0.0, X0, 3 * PERIOD, rtol=1e-9, events=[(0, 0.0, 0)], max_out=5, max_events=2)
    full = oscillator.dopri5(0.0, X0, 3 * PERIOD, rtol=1e-9, events=[(0, 0.0, 0)])
    assert capped["status"] == 0 and len(capped["t"]) == 5 and len(capped["event_t"]) == 2
    assert capped["rows_dropped"] == len(full["t"]) - 5
    assert capped["events_dropped"] == len(full["event_t"]) - 2 == 4
    np.testing.assert_array_equal(capped["t"], full["t"][:5])
    assert capped["steps"] == full["steps"]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"rtol": 0.0}, "rtol and atol must be positive"),
        ({"rtol": -1e-6}, "rtol and atol must be positive"),
        ({"atol": 0.0}, "rtol and atol must be positive"),
        ({"t_end": 0.0}, "t0 < t_end"),
        ({"t_end": -1.0}, "t0 < t_end"),
        ({"events": [(2, 0.0, 0)]}, "state index 2 out of range"),
        ({"events": [(-1, 0.0, 0)]}, "state index -1 out of range"),
        ({"events": [(0, 0.0, 2)]}, "direction must be -1, 0 or \\+1"),
        ({"x0": [1.0]}, "x0 must have 2 entries"),
    ],
)
def test_bad_arguments_raise_value_error(oscillator, kwargs, match):
    args = {"t0": 0.0, "x0": X0, "t_end": 1.0, **kwargs}
    with pytest.raises(ValueError, match=match):
        oscillator.dopri5(**args)
