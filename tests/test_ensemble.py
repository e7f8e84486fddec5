"""Ensembles in C (railsim.running.ensemble): many trajectories in one call, each exactly a single run.

Known answers:
- a member is the single RK4 run of its start and parameters, bit for bit,
  whatever the number of threads and the size of the calls (chunks);
- the harmonic oscillator x'' = -w^2 x from (A, 0): crossings of x = 0
  falling every 2 pi / w at t = (pi/2 + 2 pi k) / w, where dx/dt = -A w,
  and every cycle spans x in [-A, A];
- x' = x^2 from x0 = 1 blows up at t = 1 (status diverged); a state past
  the flange limit stops with status flange.
"""

from __future__ import annotations

import numpy as np
import pytest

import modelgen
import railsim
from railsim.model.state_roles import state_roles, wheelset_lateral
from railsim.running.ensemble import Watch, integrate_ensemble, member_parameters
from railsim.stability.equilibrium import initial_state


@pytest.fixture(scope="module")
def oscillator(build_cache):
    return modelgen.build_ode("ens_oscillator", ["x", "v"], ["v", "-w^2*x"], {"w": 2.0})


@pytest.fixture(scope="module")
def blowup(build_cache):
    return modelgen.build_ode("ens_blowup", ["x"], ["x^2"], {})


@pytest.fixture(scope="module")
def vehicle_500():
    return railsim.load_vehicle(aero="steady", V=500 / 3.6)


def _vehicle_watch(model) -> Watch:
    return Watch(
        watch=tuple(state_roles(model).lateral()),
        guard=tuple(wheelset_lateral(model)),
        flange_limit=0.014,
        diverge_limit=0.14,
        section="y_w1",
    )


def test_a_member_is_the_single_run_bit_for_bit_whatever_the_threads_and_chunks(vehicle_500):
    m = vehicle_500
    saved = m.params["V"]
    x0 = initial_state(m, disturbance=3e-3)
    X0 = np.array([x0, x0, x0, x0])
    X0[1, 3] += 1e-3
    X0[2, 14] -= 2e-3
    speeds = [500 / 3.6, 480 / 3.6, 520 / 3.6, 300 / 3.6]
    params = [{"V": v} for v in speeds]
    watch = _vehicle_watch(m)
    runs = [
        integrate_ensemble(m, X0, t_end=0.3, params=params, watch=watch, record_from=0.1, threads=t, chunk=c)
        for t, c in ((1, 1.0), (2, 1.0), (2, 0.037))
    ]
    for k, v in enumerate(speeds):
        _, X, taken = m.core.rk4(0.0, X0[k], 1e-4, 3000, 3000, m.vector({"V": v}))
        assert taken == 3000
        for r in runs:
            assert np.array_equal(r.x[k], X[-1]), k  # bit for bit
    for r in runs[1:]:
        for k in range(4):
            assert np.array_equal(r.section_t[k], runs[0].section_t[k])
            assert np.array_equal(r.section_x[k], runs[0].section_x[k])
            assert np.array_equal(r.section_range[k], runs[0].section_range[k])
        assert np.array_equal(r.record_min, runs[0].record_min)
    assert runs[1].threads == 2 and runs[0].threads == 1
    assert m.params["V"] == saved  # the model is not changed


def test_poincare_samples_of_the_harmonic_oscillator_are_exact(oscillator):
    w, A = 2.0, 0.5
    watch = Watch(watch=("x", "v"), section="x", section_direction=-1)
    r = integrate_ensemble(oscillator, [[A, 0.0], [2 * A, 0.0]], t_end=20.0, dt=1e-3, watch=watch, record_from=1.0)
    for k, amp in enumerate((A, 2 * A)):
        t = r.section_t[k]
        expected = (np.pi / 2 + 2 * np.pi * np.arange(1, t.size + 1)) / w
        expected = expected[expected >= 1.0][: t.size]
        np.testing.assert_allclose(t, expected, atol=1e-9)  # RK4 phase error and Hermite location: far below dt
        np.testing.assert_allclose(r.section_x[k][:, 0], 0.0, atol=1e-12)
        np.testing.assert_allclose(r.section_x[k][:, 1], -amp * w, rtol=1e-8)
        # every whole cycle spans [-amp, amp]; RK4 samples it every dt, so the range is within (w dt)^2 of it
        np.testing.assert_allclose(r.section_range[k][1:, 0], amp, rtol=2e-6)
        assert r.record_amplitude[k][0] == pytest.approx(amp, rel=2e-6)
    assert r.status == ["ok", "ok"]


def test_per_member_parameters_change_the_frequency(oscillator):
    watch = Watch(watch=("x", "v"), section="x")
    r = integrate_ensemble(oscillator, [[1.0, 0.0]] * 3, params=[{"w": 1.0}, {"w": 2.0}, {"w": 3.0}], t_end=30.0,
                           dt=1e-3, watch=watch)
    for k, w in enumerate((1.0, 2.0, 3.0)):
        assert np.mean(np.diff(r.section_t[k])) == pytest.approx(2 * np.pi / w, rel=1e-9)


def test_stroboscopic_samples_every_period(oscillator):
    w = 2.0
    period = 2 * np.pi / w
    r = integrate_ensemble(oscillator, [[1.0, 0.0]], t_end=10 * period, dt=period / 1000, strobe_period=period)
    assert r.strobe_t[0].size == 11
    np.testing.assert_allclose(r.strobe_t[0], period * np.arange(11), rtol=1e-12)
    np.testing.assert_allclose(r.strobe_x[0][:, 0], 1.0, atol=1e-9)  # the same point every period


def test_a_blow_up_is_diverged_and_a_guard_stops_at_its_limit(blowup, oscillator):
    r = integrate_ensemble(blowup, [[1.0], [-1.0]], t_end=2.0, dt=1e-4, watch=Watch(guard=("x",), diverge_limit=1e6))
    assert r.status == ["diverged", "ok"]
    assert r.t[0] == pytest.approx(1.0, abs=1e-3)  # x = 1/(1 - t) passes 1e6 at t = 1 - 1e-6
    assert r.x[1][0] == pytest.approx(-1.0 / 3.0, rel=1e-9)  # x = -1/(1 + t)
    guard = Watch(guard=("x",), flange_limit=0.8)
    # amplitudes 0.5 (never at the limit), 0.95 from x = 0 (x = 0.95 sin 2t passes 0.8 at t = asin(0.8/0.95)/2)
    # and 1.0 (past it at the start: no step)
    r = integrate_ensemble(oscillator, [[0.5, 0.0], [0.0, 1.9], [1.0, 0.0]], t_end=5.0, dt=1e-3, watch=guard)
    assert r.status == ["ok", "flange", "flange"]
    assert r.t[1] == pytest.approx(np.arcsin(0.8 / 0.95) / 2, abs=1e-3) and abs(r.x[1][0]) > 0.8
    assert r.steps[2] == 0 and r.t[2] == 0.0


def test_wheel_lift_is_recorded_in_c(vehicle_500):
    m = vehicle_500
    loads = [k for k, o in enumerate(m.output_info) if o.get("quantity") == "wheel load"]
    assert len(loads) == 8
    x0 = initial_state(m, disturbance=0.0)
    watch = Watch(guard=tuple(wheelset_lateral(m)), flange_limit=0.014, wheel_loads=tuple(loads), lift_load=0.0)
    ok = integrate_ensemble(m, [x0], t_end=0.05, watch=watch)
    assert ok.status == ["ok"]
    q_min = float(np.min(m.outputs_many(np.zeros(1), x0[None])[0][loads]))
    lifted = integrate_ensemble(m, [x0], t_end=0.05, watch=Watch(wheel_loads=tuple(loads), lift_load=q_min + 1.0))
    assert lifted.status == ["wheel-lift"] and lifted.steps[0] == 0


def test_dopri5_members_follow_the_single_run(oscillator):
    watch = Watch(watch=("x", "v"), section="x")
    r = integrate_ensemble(oscillator, [[1.0, 0.0], [0.2, 0.0]], t_end=10.0, method="dopri5", rtol=1e-10, atol=1e-12,
                           watch=watch, record_from=1.0)
    one = oscillator.core.dopri5(0.0, [1.0, 0.0], 10.0, rtol=1e-10, atol=1e-12, p=oscillator.p)
    np.testing.assert_allclose(r.x[0], one["x"][-1], atol=1e-8)
    np.testing.assert_allclose(r.x[0], [np.cos(20.0), -2 * np.sin(20.0)], atol=1e-8)
    expected = (np.pi / 2 + 2 * np.pi * np.arange(0, 4)) / 2.0
    np.testing.assert_allclose(r.section_t[1], expected[(expected >= 1.0) & (expected <= 10.0)], atol=1e-8)
    assert r.status == ["ok", "ok"]


def test_bad_ensembles_are_refused_in_one_line(oscillator):
    with pytest.raises(ValueError, match="x0 must have shape"):
        integrate_ensemble(oscillator, [[1.0, 0.0, 3.0]], t_end=1.0)
    with pytest.raises(ValueError, match="finite"):
        integrate_ensemble(oscillator, [[np.nan, 0.0]], t_end=1.0)
    with pytest.raises(KeyError, match="no parameter 'q'"):
        member_parameters(oscillator, [{"q": 1.0}], 1)
    with pytest.raises(ValueError, match="2 parameter sets for 1 members"):
        member_parameters(oscillator, [{}, {}], 1)
    with pytest.raises(ValueError, match="rk4 or dopri5"):
        integrate_ensemble(oscillator, [[1.0, 0.0]], t_end=1.0, method="euler")
