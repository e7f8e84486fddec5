"""Periodic orbits: variational equations in C, shooting, Floquet multipliers, continuation through folds.

Known answers:
- the harmonic oscillator's flow and its derivative in closed form, with the
  sensitivity to ω;
- the subcritical Hopf normal form r' = r(μ + r² − r⁴), θ' = ω: orbits at
  μ = r⁴ − r², period 2π/ω, nontrivial multiplier exp(2π/ω · f'(r)) with
  f'(r) = μ + 3r² − 5r⁴ = 2r² − 4r⁴ on the orbit, a fold of cycles at
  r² = 1/2, μ = −1/4 (stable outer branch, unstable inner one).
"""

from __future__ import annotations

import numpy as np
import pytest

import modelgen
from railsim.analysis import continue_periodic_orbits, find_periodic_orbit
from railsim.analysis.flow import TangentFlow
from railsim.analysis.periodic import ContinuationError

OMEGA = 2.0


@pytest.fixture(scope="module")
def hopf(build_cache):
    rhs = "mu + (x^2 + y^2) - (x^2 + y^2)^2"
    return modelgen.build_ode(
        "hopf_subcritical", ["x", "y"], [f"x*({rhs}) - omega*y", f"y*({rhs}) + omega*x"], {"mu": 0.0, "omega": OMEGA}
    )


@pytest.fixture(scope="module")
def oscillator(build_cache):
    return modelgen.build_ode("tl_oscillator", ["q", "v"], ["v", "-w^2*q"], {"w": OMEGA})


def exact_multiplier(r):
    return np.exp(2 * np.pi / OMEGA * (2 * r**2 - 4 * r**4))


def test_tangent_integrators_give_the_exact_flow_derivative_and_parameter_sensitivity(oscillator):
    # q = q0 cos wt + v0/w sin wt: dphi/dx0 = [[c, s/w], [-w s, c]]; d q/dw at (1, 0) = -t sin wt,
    # d v/dw = -sin wt - w t cos wt
    t = 1.3
    c, s = np.cos(OMEGA * t), np.sin(OMEGA * t)
    exact_M = np.array([[c, s / OMEGA], [-OMEGA * s, c]])
    exact_dp = np.array([-t * s, -s - OMEGA * t * c])
    Y0 = np.hstack([np.eye(2), np.zeros((2, 1))])
    p = oscillator.p
    r = oscillator.core.tangent_dopri5(0.0, [1.0, 0.0], Y0, t, rtol=1e-11, atol=1e-13, param=0, param_step=1e-6, p=p)
    assert r["status"] == 0 and r["t"] == t
    np.testing.assert_allclose(r["Y"][:, :2], exact_M, atol=1e-9)
    np.testing.assert_allclose(r["Y"][:, 2], exact_dp, atol=1e-8)
    rk = oscillator.core.tangent_rk4(0.0, [1.0, 0.0], Y0, t / 2000, 2000, param=0, param_step=1e-6, p=p)
    np.testing.assert_allclose(rk["Y"][:, :2], exact_M, atol=1e-10)
    np.testing.assert_allclose(rk["Y"][:, 2], exact_dp, atol=1e-8)
    # the state follows the same path as the plain integrator
    plain = oscillator.core.dopri5(0.0, [1.0, 0.0], t, rtol=1e-11, atol=1e-13, p=oscillator.p)
    np.testing.assert_allclose(r["x"], plain["x"][-1], atol=1e-12)


def test_tangent_step_control_covers_the_state_only(oscillator):
    # huge tangent vectors would force tiny steps if they entered the error norm
    small = oscillator.core.tangent_dopri5(0.0, [1.0, 0.0], np.eye(2), 3.0, rtol=1e-8, p=oscillator.p)
    large = oscillator.core.tangent_dopri5(0.0, [1.0, 0.0], 1e12 * np.eye(2), 3.0, rtol=1e-8, p=oscillator.p)
    plain = oscillator.core.dopri5(0.0, [1.0, 0.0], 3.0, rtol=1e-8, p=oscillator.p)
    assert small["steps"] == large["steps"] == plain["steps"]
    np.testing.assert_allclose(large["Y"], 1e12 * small["Y"], rtol=1e-12)


def test_dopri5_resumes_with_its_step_control(oscillator):
    """Chunked runs that pass ctrl on follow the uninterrupted step sequence closely."""
    x0 = np.array([1.0, 0.0])
    whole = oscillator.core.dopri5(0.0, x0, 10.0, rtol=1e-6, atol=1e-9, p=oscillator.p)
    ctrl, x, t, calls = None, x0, 0.0, 0
    for t_next in np.arange(0.37, 10.0 + 1e-9, 0.37).tolist() + [10.0]:
        t_next = min(t_next, 10.0)
        if t_next <= t:
            continue
        r = oscillator.core.dopri5(t, x, t_next, rtol=1e-6, atol=1e-9, ctrl=ctrl, p=oscillator.p)
        ctrl, x, t, calls = r["ctrl"], r["x"][-1], t_next, calls + r["rhs_calls"]
    # one extra first-stage call per chunk, a few shortened steps; no restart of the initial-step guess
    assert calls < 1.5 * whole["rhs_calls"]
    assert np.max(np.abs(x - whole["x"][-1])) < 2e-6


def test_shooting_finds_the_period_of_a_known_limit_cycle(hopf):
    assert hopf.params["mu"] == 0.0  # stable cycle r = 1, period pi
    orbit = find_periodic_orbit(hopf, [1.1, 0.05], period=3.0)
    assert abs(orbit.period - 2 * np.pi / OMEGA) < 1e-6
    assert np.hypot(*orbit.state) == pytest.approx(1.0, abs=1e-8)
    assert orbit.stable
    (mu,) = orbit.nontrivial_multipliers()
    assert abs(mu) == pytest.approx(exact_multiplier(1.0), rel=1e-2)
    assert orbit.multipliers[orbit.trivial] == pytest.approx(1.0, abs=1e-6)
    # the period estimate from the section returns gives the same orbit
    estimated = find_periodic_orbit(hopf, [1.1, 0.05])
    assert abs(estimated.period - np.pi) < 1e-6


def test_continuation_turns_at_the_fold_of_cycles_with_the_known_multipliers(hopf):
    branch = continue_periodic_orbits(hopf, "mu", [1.0, 0.0], 0.0, -0.5)
    assert hopf.params["mu"] == 0.0  # the model is unchanged
    assert branch.folds.size == 1
    assert abs(branch.folds[0] + 0.25) < 1e-4
    assert np.hypot(*branch.fold_orbits[0].state) == pytest.approx(np.sqrt(0.5), abs=1e-3)
    r = branch.dof_amplitude("x")
    np.testing.assert_allclose(branch.param, r**4 - r**2, atol=1e-7)
    np.testing.assert_allclose(branch.period, np.pi, rtol=1e-8)
    nontrivial = np.array([branch.orbit(i).nontrivial_multipliers()[0] for i in range(len(branch))])
    np.testing.assert_allclose(np.abs(nontrivial), exact_multiplier(r), rtol=1e-2)
    # stable outside the fold (r^2 > 1/2), unstable inside; the branch goes on to the Hopf point
    np.testing.assert_array_equal(branch.stable, r**2 > 0.5)
    assert branch.param[branch.stable].min() > -0.25 - 1e-4
    assert branch.status == "collapsed" and r.min() < 0.2
    assert [b.kind for b in branch.bifurcations] == ["fold"]
    assert branch.bifurcations[0].param == pytest.approx(-0.25, abs=1e-4)


def test_continuation_can_stop_at_the_first_fold(hopf):
    branch = continue_periodic_orbits(hopf, "mu", [1.0, 0.0], 0.0, -0.5, max_folds=1)
    assert branch.status == "folds" and branch.folds.size == 1
    assert branch.param.min() > -0.25 - 1e-4


def test_an_equilibrium_is_not_a_periodic_orbit(hopf):
    with pytest.raises(ContinuationError):
        find_periodic_orbit(hopf.with_params(mu=-1.0), [0.0, 0.0], period=1.0)


def test_neutral_states_are_left_out_of_the_periodicity(build_cache):
    # z drifts (z' = 1 + x^2): it never repeats, and no equation depends on it
    m = modelgen.build_ode(
        "hopf_drift",
        ["x", "y", "z"],
        ["x*(1 - x^2 - y^2) - y", "y*(1 - x^2 - y^2) + x", "1 + x^2"],
        {},
    )
    flow = TangentFlow(m)
    assert flow.neutral == [2]
    orbit = find_periodic_orbit(m, [1.2, 0.0, 5.0], period=6.0)
    assert orbit.period == pytest.approx(2 * np.pi, abs=1e-7)
    assert orbit.n_neutral == 1
    # multipliers: the neutral 1, the trivial 1 and exp(-2 * 2 pi) of the radial direction
    assert sorted(np.abs(orbit.multipliers)) == pytest.approx([np.exp(-4 * np.pi), 1.0, 1.0], rel=1e-5)
    assert orbit.stable
