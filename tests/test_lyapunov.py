"""Lyapunov spectra by Benettin's method on the variational equations in C.

Known answers:
- Lorenz-63 (σ = 10, ρ = 28, β = 8/3): (0.9056, 0, −14.572), sum −(σ + 1 + β) = −13.6667;
- two uncoupled Stuart–Landau oscillators z' = (μ + iω) z − |z|² z: each a
  limit cycle |z|² = μ with exponents (0, −2μ), together a 2-torus
  (0, 0, −2μ₁, −2μ₂);
- Liouville: the full spectrum sums to the time mean of the trace of J;
- an autonomous limit cycle has a zero exponent (the phase along the orbit).
"""

from __future__ import annotations

import numpy as np
import pytest

import modelgen
import railsim
from railsim.analysis import find_periodic_orbit
from railsim.analysis.lyapunov import lyapunov_spectrum, trace_mean
from railsim.stability.equilibrium import initial_state

pytestmark = pytest.mark.slow  # a full critical-speed, bifurcation or study run per module

LORENZ = ["sigma*(y - x)", "x*(rho - z) - y", "x*y - beta*z"]


@pytest.fixture(scope="module")
def lorenz(build_cache):
    return modelgen.build_ode("lyap_lorenz", ["x", "y", "z"], LORENZ, {"sigma": 10.0, "rho": 28.0, "beta": 8 / 3})


@pytest.fixture(scope="module")
def stuart_landau(build_cache):
    def osc(i):
        r2 = f"(a{i}^2 + b{i}^2)"
        return [f"mu{i}*a{i} - w{i}*b{i} - {r2}*a{i}", f"w{i}*a{i} + mu{i}*b{i} - {r2}*b{i}"]

    return modelgen.build_ode(
        "lyap_stuart_landau",
        ["a1", "b1", "a2", "b2"],
        osc(1) + osc(2),
        {"mu1": 1.0, "w1": 2.0, "mu2": 0.5, "w2": np.pi},
    )


def test_lorenz_spectrum_and_sum(lorenz):
    r = lyapunov_spectrum(lorenz, [1.0, 1.0, 20.0], t_end=4100.0, dt=0.01, t_transient=100.0)
    assert r.exponents.shape == (3,)
    assert r.exponents[0] == pytest.approx(0.9056, rel=0.01)
    assert abs(r.exponents[1]) < 0.01 * 0.9056
    assert r.exponents[2] == pytest.approx(-14.572, rel=0.01)
    assert r.sum == pytest.approx(-(10 + 1 + 8 / 3), abs=1e-3)
    # the history converges to the result and is ordered like it
    assert r.history.shape[1] == 3 and r.history_t[-1] == pytest.approx(4000.0)
    np.testing.assert_allclose(r.history[-1], r.exponents)
    assert r.kaplan_yorke_dimension == pytest.approx(2.06, abs=0.01)


def test_lorenz_largest_alone_matches_the_full_spectrum(lorenz):
    full = lyapunov_spectrum(lorenz, [1.0, 1.0, 20.0], t_end=1100.0, dt=0.01, t_transient=100.0)
    top = lyapunov_spectrum(lorenz, [1.0, 1.0, 20.0], t_end=1100.0, dt=0.01, t_transient=100.0, k=1)
    # the leading tangent vector is the first QR column either way: the same number up to rounding
    assert top.exponents[0] == pytest.approx(full.exponents[0], rel=1e-6)


def test_stuart_landau_torus(stuart_landau):
    r = lyapunov_spectrum(stuart_landau, [0.5, 0.1, 0.2, 0.3], t_end=520.0, dt=0.01, t_transient=20.0)
    np.testing.assert_allclose(r.exponents[:2], 0.0, atol=2e-3)
    np.testing.assert_allclose(r.exponents[2:], [-1.0, -2.0], rtol=5e-3)


def test_forcing_phase_adds_a_zero(stuart_landau):
    r = lyapunov_spectrum(stuart_landau, [0.5, 0.1, 0.2, 0.3], t_end=60.0, dt=0.01, k=3, forcing_phase=True)
    assert r.exponents.size == 4 and r.history.shape[1] == 4
    assert np.count_nonzero(r.exponents == 0.0) == 1
    assert np.all(np.diff(r.exponents) <= 0)


def test_bad_arguments(lorenz):
    with pytest.raises(ValueError, match="k must be between 1 and 3"):
        lyapunov_spectrum(lorenz, [1.0, 1.0, 20.0], t_end=1.0, dt=0.01, k=4)
    with pytest.raises(ValueError, match="t_transient < t_end"):
        lyapunov_spectrum(lorenz, [1.0, 1.0, 20.0], t_end=1.0, dt=0.01, t_transient=2.0)
    with pytest.raises(ValueError, match="dt must be positive"):
        lyapunov_spectrum(lorenz, [1.0, 1.0, 20.0], t_end=1.0, dt=0.0)


@pytest.fixture(scope="module")
def vehicle_cycle():
    """The hunting cycle at 550 km/h without aerodynamic loads: (model, periodic orbit by shooting).

    The vehicle without loads is used because with the S1002/60E1 pair the
    motion under steady loads is not periodic: the steady crosswind moves
    wheelsets 3–4 onto the contact-point jump, shooting does not converge from
    a settled state at 375–550 km/h, and the crossing period jitters by
    0.3–0.5 ms.  Without loads the cycle is a stable periodic orbit.
    """
    model = railsim.load_vehicle(aero="none", V=550 / 3.6)
    x0 = initial_state(model, disturbance=3e-3)
    _, X, taken = model.core.rk4(0.0, x0, 1e-4, 120_000, 120_000, p=model.p)
    assert taken == 120_000
    orbit = find_periodic_orbit(model, X[-1], period=0.048, method="rk4", dt=1e-4, tol=1e-7)
    return model, orbit


def test_vehicle_full_spectrum_obeys_liouville():
    model = railsim.load_vehicle(aero="unsteady", V=550 / 3.6)
    x = initial_state(model, disturbance=3e-3)
    r = lyapunov_spectrum(model, x, t_end=0.5, dt=1e-4)
    assert r.exponents.size == model.n_states - 4  # the four spin angles β_w are neutral
    assert sorted(r.neutral) == ["beta_w1", "beta_w2", "beta_w3", "beta_w4"]
    expected = trace_mean(model, x, t0=0.0, t1=0.5, dt=1e-4)
    assert r.sum == pytest.approx(expected, rel=1e-3)
    assert np.all(np.diff(r.exponents) <= 0)


def test_vehicle_limit_cycle_has_a_zero_exponent(vehicle_cycle):
    """On the hunting cycle the top exponent is the phase's, 0; the next one is the least damped Floquet pair's.

    The tangent vectors align with the cycle over 400 periods first (the pair
    decays at 0.27 1/s, so alignment takes seconds), and the average runs over
    a whole number of periods, so the norm of f along the orbit, which the
    phase direction follows, ends where it started.
    """
    model, orbit = vehicle_cycle
    P = orbit.period
    r = lyapunov_spectrum(model, orbit.state, t_end=800 * P, dt=1e-4, k=3, t_transient=400 * P)
    assert abs(r.exponents[0]) < 0.01
    others = sorted(
        (m for j, m in enumerate(orbit.multipliers) if j != orbit.trivial and abs(m - 1) > 1e-9), key=abs, reverse=True
    )
    pair, third = np.log(np.abs([others[0], others[2]])) / P  # the least damped pair is complex: one modulus
    assert pair < -0.1
    assert r.exponents[1] == pytest.approx(pair, abs=0.02)
    assert third - 0.02 < r.exponents[2] < pair + 0.02
