"""Nonlinear critical speed of the vehicle: variational equations, shooting, path following and ramp agree.

The case: new S1002/60E1 1:40 without aerodynamic loads, whose front bogie
settles at 550 km/h on a 1 mm, 20.8 Hz wheelset cycle (a subcritical
hunting cycle: the linear critical speed is 1143 km/h).  Its fold is found
independently by simulation (path following, ramp) and by continuation of
the periodic orbit.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import railsim
from railsim.analysis import find_periodic_orbit
from railsim.analysis.flow import TangentFlow
from railsim.jsonout import strict
from railsim.stability import critical
from railsim.stability.equilibrium import equilibrium, initial_state

pytestmark = pytest.mark.slow  # a full critical-speed, bifurcation or study run per module

V_START = 550 / 3.6


@pytest.fixture(scope="module")
def model():
    return railsim.load_vehicle(aero="none", V=V_START)


@pytest.fixture(scope="module")
def cycle(model):
    """A state on the front-bogie wheelset cycle at 550 km/h (3 mm on wheelset 1, 12 s)."""
    r = railsim.simulate(model, t_end=12.0, x0=initial_state(model), dt=1e-4, output_dt=1e-3)
    assert r.ok
    return r.x[-1].copy()


@pytest.fixture(scope="module")
def orbit(model, cycle):
    return find_periodic_orbit(model, cycle, period=1 / 20.85, method="rk4", dt=1e-4, tol=1e-7)


@pytest.fixture(scope="module")
def folds(model, cycle):
    """The fold by the three methods (km/h)."""
    out = {
        "path": critical.path_following(model, cycle, np.arange(550, 299, -25) / 3.6),
        "shooting": critical.shooting(model, cycle, V_START, 250 / 3.6, period=1 / 20.85),
        "ramp": critical.ramp(model, cycle, V_START, v_end=250 / 3.6),
    }
    assert model.params["V"] == V_START  # the methods leave the model as it was
    return out


def _scaled_error(M, M_ref, scale):
    """max |D⁻¹ (M − M_ref) D| / max |D⁻¹ M_ref D| with D the state scales."""
    S = M / scale[:, None] * scale[None, :]
    S_ref = M_ref / scale[:, None] * scale[None, :]
    return float(np.max(np.abs(S - S_ref)) / np.max(np.abs(S_ref)))


def test_monodromy_from_the_variational_equations_matches_finite_differences_of_the_c_flow(model, orbit):
    x0, T = orbit.state, orbit.period
    scale = np.maximum(orbit.amplitude, 1e-3 * orbit.amplitude.max())
    # DOPRI5 at 1e-12: steps across the break points of the damper characteristics (where J jumps) integrate the
    # tangents to first order only, so they need a tighter tolerance than the state (1e-10 gives 1.6e-5)
    for flow, fd_step in ((TangentFlow(model, method="rk4", dt=1e-4), 1e-6), (TangentFlow(model, rtol=1e-12), 1e-4)):
        M = flow(x0, 0.0, T).M
        fd_flow = flow if flow.method == "rk4" else TangentFlow(model, rtol=1e-13, atol=1e-17)
        M_fd = np.eye(model.n_states)
        for j in flow.keep:
            h = fd_step * scale[j]
            e = np.zeros(model.n_states)
            e[j] = h
            M_fd[:, j] = (fd_flow.final_state(x0 + e, 0.0, T) - fd_flow.final_state(x0 - e, 0.0, T)) / (2 * h)
        assert _scaled_error(M, M_fd, scale) <= 1e-5, flow.method
    # the neutral spin angles: unit columns, exactly
    for j in flow.neutral:
        np.testing.assert_array_equal(M[:, j], np.eye(model.n_states)[:, j])


def test_the_shooting_orbit_returns_to_itself_after_ten_periods(model, orbit):
    assert orbit.stable and abs(orbit.frequency - 20.85) < 0.1
    scale = np.maximum(orbit.amplitude, 1e-3 * orbit.amplitude.max())
    steps = int(np.ceil(orbit.period / 1e-4 - 1e-9))
    _, X, taken = model.core.rk4(0.0, orbit.state, orbit.period / steps, 10 * steps, steps, p=model.p)
    assert taken == 10 * steps
    keep = TangentFlow(model).keep
    drift = np.max(np.abs(X[1:, keep] - orbit.state[keep]) / scale[keep])
    assert drift <= 1e-6
    # the orbit of the exact flow (DOPRI5, rtol 1e-10) differs from that of the paper's RK4 at 1e-4 s by the
    # discretisation error only
    exact = find_periodic_orbit(model, orbit.state, period=orbit.period, rtol=1e-10, tol=1e-7)
    assert abs(exact.period / orbit.period - 1) < 1e-4
    np.testing.assert_allclose(exact.amplitude[keep], orbit.amplitude[keep], rtol=0, atol=1e-2 * orbit.amplitude.max())


def test_path_following_and_shooting_agree_on_the_fold_and_the_ramp_within_two_percent(folds):
    path, shoot, ramp = (folds[k].speed for k in ("path", "shooting", "ramp"))
    assert path is not None and shoot is not None and ramp is not None
    assert abs(path / shoot - 1) <= 0.01
    assert abs(ramp / shoot - 1) <= 0.02
    lo, hi = folds["path"].bracket
    assert hi - lo <= 0.5 / 3.6 + 1e-9
    # the cycle at the fold is small but finite, with a multiplier at +1
    assert 1e-4 < folds["shooting"].amplitudes["y_w1"] < 1e-3
    mult = folds["shooting"].details["fold_multipliers"]
    assert np.min(np.abs(mult - 1.0)) < 0.05
    # the subcritical fold lies far below the linear critical speed (1143 km/h)
    assert 300 / 3.6 < shoot < 400 / 3.6


def test_below_the_fold_disturbances_decay_and_above_it_the_cycle_persists(model, cycle, folds):
    fold = folds["shooting"].speed
    x_above = folds["path"].branch[-1].state  # the lowest cycle of the path following
    below = model.with_params(V=0.97 * fold)
    x_eq = equilibrium(below)
    for x0 in (critical.bogie_disturbance(below, x_eq), x_above):
        s = critical.settle(below, x0, t_max=30.0)
        assert s.size < 0.1 * folds["shooting"].amplitudes["y_w2"]
    s = critical.settle(model.with_params(V=1.03 * fold), x_above, t_max=30.0)
    assert s.verdict == "persists" and s.size > 2e-4


def test_strict_json_has_no_nan_or_infinity():
    out = strict({"a": float("nan"), "b": [1.0, float("inf")], "c": np.float64(2.0), "d": np.array([np.nan, 1])})
    assert out == {"a": None, "b": [1.0, None], "c": 2.0, "d": [None, 1.0]}
    json.dumps(out, allow_nan=False)


def test_critical_speed_command_prints_the_contract_keys_as_strict_json(capsys):
    from railsim.cli.main import main

    rc = main(
        [
            "critical-speed",
            "--aero",
            "none",
            "--method",
            "path",
            "--step-kmh",
            "100",
            "--min-kmh",
            "250",
            "--quiet",
            "--json",
        ]
    )
    assert rc == 0
    text = capsys.readouterr().out
    out = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-strict JSON constant {c}"))
    for key in (
        "nonlinear_critical_speed_kmh",
        "linear_critical_speed_kmh",
        "method",
        "contact",
        "frequency_hz",
        "amplitudes_mm",
        "branch",
    ):
        assert key in out
    for key in ("spread_kmh", "members", "attractor", "bifurcation_type", "bracket_kmh"):
        assert key in out
    assert out["method"] == "path" and out["contact"] == "S1002/60E1 1:40"
    assert out["nonlinear_critical_speed_kmh"] == pytest.approx(349.0, rel=0.01)
    lo, hi = out["spread_kmh"]
    assert lo <= out["nonlinear_critical_speed_kmh"] <= hi + 0.25
    assert out["attractor"] in ("periodic", "quasi-periodic", "chaotic", "flange-bounded")
    assert out["bifurcation_type"] == "subcritical"  # far below the linear 1143.5 km/h
    assert len(out["members"]) >= 8 and {m["step_kmh"] for m in out["members"]} == {100.0, 200.0}
    assert out["linear_critical_speed_kmh"] == pytest.approx(1143.5, abs=1.0)
    assert set(out["amplitudes_mm"]) == {"y_w1", "y_w2", "y_w3", "y_w4", "y_f1", "y_f2", "y_c"}
    point = out["branch"][0]
    assert set(point) == {"speed_kmh", "amplitudes_mm", "frequency_hz", "stable", "state"}
    assert len(point["state"]) == len(out["state_names"]) == 62


def test_critical_speed_command_rejects_bad_input_in_one_line(capsys):
    from railsim.cli.main import main

    assert main(["critical-speed", "--method", "guess", "--quiet"]) == 2
    assert main(["critical-speed", "--aero", "unsteady", "--method", "ramp", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith("railsim critical-speed: error:") for line in err)
    assert "only path following" in err[1]


def test_the_bogie_hunting_of_a_low_conicity_cone_folds_just_below_its_hopf_point():
    """flanged-cone:0.03 under steady loads with 50 km/h steps (half the ensemble in 100 km/h steps): the
    rear-bogie hunting, 1.4 Hz and 4.6 mm, found at 879 km/h (linear 754.4 + two and a half steps), is
    followed down to a fold just below the linear critical speed: subcritical, 753.3 km/h as with 25 km/h
    steps (753.31 with 25 and with 50 km/h steps, and with the round-off stand-in).  The single-trajectory
    path following gave 823.3 km/h on one machine, 754.2 on another and none on a third."""
    model = railsim.load_vehicle(aero="steady", contact="flanged-cone:0.03")
    res = critical.nonlinear_critical_speed(model, method="path", step=50 / 3.6)
    assert 3.6 * res.linear_speed == pytest.approx(754.4, abs=0.2)
    assert 3.6 * res.speed == pytest.approx(753.3, abs=1.0)
    assert res.speed < res.linear_speed and res.bifurcation_type == "subcritical"
    assert res.critical[1].frequency == pytest.approx(1.41, abs=0.03)  # rear-bogie lateral hunting
    a = res.attractor
    assert a.hunting and a.size > 3e-3  # a large cycle at the fold: subcritical, not born at zero amplitude
    lo, hi = res.spread
    assert 3.6 * (hi - lo) < 2.0
