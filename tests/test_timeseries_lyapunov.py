"""Lyapunov exponents from one time series (Eckmann–Ruelle / Sano–Sawada / BBA local maps).

Known answers:
- Lorenz-63 (σ=10, ρ=28, β=8/3): λ = 0.9056, 0, −14.572 1/s.  Time-series
  estimates of λ1 are good to about 10 % (the tolerance used; measured
  here ≈ 1 %, and within 5 % on other 300-time-unit segments and sample
  rates), λ2 lands within about ±0.15 1/s of 0 (one sixth of λ1; measured
  −0.04).  λ3 is poorly determined by every such method, because the
  attractor (dimension 2.06) hardly samples its contracting direction:
  only "clearly negative" is asserted (measured −9.4).
- A forced van der Pol oscillator x'' − μ(1 − x²)x' + x = F cos Ωt with
  μ = 1, F = 1, Ω = 1.618 rad/s is quasi-periodic (response at 0.952 and
  1.618 rad/s; the equation-based spectrum is 0, 0, −1.0).  From x(t) in a
  4-D embedding: λ1, λ2 within ±0.02 1/s of 0 (2 % of the response's
  angular frequency; measured below 0.002), λ3 negative and below λ2 (its
  value, −0.09, is not the true −1.0: recorded on the torus, the data do not
  sample the contracting direction) — what the paper's Fig. 15 shows.
- The unforced van der Pol cycle (μ = 1, periodic): λ1 within ±0.02 1/s of 0.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from railsim.analysis import (
    SeriesLyapunov,
    convergence,
    delay_embedding,
    lyapunov_from_series,
    mutual_information_lag,
)
from railsim.plots.figures import plot_lyapunov_convergence

pytestmark = pytest.mark.slow  # a full critical-speed, bifurcation or study run per module

LORENZ = np.array([0.9056, 0.0, -14.572])
DT_LORENZ = 0.01


def _lorenz(_t, u, s=10.0, r=28.0, b=8.0 / 3.0):
    x, y, z = u
    return [s * (y - x), x * (r - z) - y, x * y - b * z]


def _vdp(t, u, mu, force, omega):
    x, v = u
    return [v, mu * (1.0 - x * x) * v - x + force * np.cos(omega * t)]


def _sampled(rhs, u0, dt, transient, duration, args=()):
    t = np.arange(0.0, transient + duration, dt)
    sol = solve_ivp(rhs, (0.0, t[-1]), u0, t_eval=t, args=args, method="DOP853", rtol=1e-10, atol=1e-12)
    assert sol.success
    keep = t >= transient - 0.5 * dt
    x = sol.y[0][keep]
    return dt * np.arange(x.size), x


@pytest.fixture(scope="module")
def lorenz_x():
    """x(t) of Lorenz-63, 300 time units after a transient of 50, sampled every 0.01."""
    return _sampled(_lorenz, [1.0, 1.0, 1.0], DT_LORENZ, 50.0, 300.0)


@pytest.fixture(scope="module")
def lorenz_estimate(lorenz_x):
    return lyapunov_from_series(*lorenz_x, dim=3)


def test_delay_embedding_rows():
    x = np.arange(10.0)
    emb = delay_embedding(x, 3, 2)
    assert emb.shape == (6, 3)
    np.testing.assert_array_equal(emb[0], [0, 2, 4])
    np.testing.assert_array_equal(emb[-1], [5, 7, 9])
    with pytest.raises(ValueError):
        delay_embedding(x, 4, 4)


def test_lag_is_the_mutual_information_minimum(lorenz_x):
    _, x = lorenz_x
    # the first minimum of Lorenz x's mutual information lies at about 0.16 s
    assert 0.12 <= mutual_information_lag(x) * DT_LORENZ <= 0.20
    # a sine: near a quarter period (100 samples a period), not a one-sample wiggle of the estimate
    t = np.arange(0.0, 100.0, 0.01)
    assert 12 <= mutual_information_lag(np.sin(2 * np.pi * t)) <= 40


def test_lorenz_spectrum(lorenz_estimate):
    est = lorenz_estimate
    assert isinstance(est, SeriesLyapunov)
    assert est.exponents.shape == (3,) and np.all(np.diff(est.exponents) <= 0)
    assert est.dim == 3 and est.dt == pytest.approx(DT_LORENZ)
    assert est.lag >= 1 and est.horizon == max(1, round(est.lag / 4))
    lam1, lam2, lam3 = est.exponents
    assert abs(lam1 - LORENZ[0]) < 0.10 * LORENZ[0]
    assert abs(lam2) < 0.15
    assert lam3 < -5.0  # clearly negative; its value is not what the method can give
    # the running estimate ends at the reported exponents and spans the series
    np.testing.assert_allclose(est.history[-1], est.exponents)
    assert est.history_t[-1] == pytest.approx(300.0, abs=1.0)


def test_lorenz_local_quadratic_maps(lorenz_x):
    lam = lyapunov_from_series(*lorenz_x, dim=3, order=2).exponents
    assert abs(lam[0] - LORENZ[0]) < 0.10 * LORENZ[0]
    assert abs(lam[1]) < 0.15
    assert lam[2] < -5.0


def test_convergence_with_length(lorenz_x, lorenz_estimate):
    t, x = lorenz_x
    lengths, est = convergence(t, x, [10.0, 30.0, 300.0], dim=3)
    np.testing.assert_allclose(lengths, [10.0, 30.0, 300.0])
    assert est.shape == (3, 3)
    err = np.abs(est[:, 0] - LORENZ[0])
    assert err[-1] < 0.10 * LORENZ[0]
    assert err[-1] <= err[:-1].max()
    # the full length repeats the single estimate (same lag from the whole series)
    np.testing.assert_allclose(est[-1], lorenz_estimate.exponents)
    with pytest.raises(ValueError):
        convergence(t, x, [400.0], dim=3)


def test_quasi_periodic_forced_van_der_pol():
    t, x = _sampled(_vdp, [2.0, 0.0], 0.05, 200.0, 1000.0, args=(1.0, 1.0, 1.618))
    est = lyapunov_from_series(t, x, dim=4)
    lam1, lam2, lam3 = est.exponents
    assert abs(lam1) < 0.02 and abs(lam2) < 0.02
    assert lam3 < -0.05 and lam3 < lam2 - 0.05


def test_periodic_van_der_pol():
    t, x = _sampled(_vdp, [2.0, 0.0], 0.05, 200.0, 300.0, args=(1.0, 0.0, 0.0))
    est = lyapunov_from_series(t, x, dim=3, k=2)
    assert est.exponents.shape == (2,)
    assert abs(est.exponents[0]) < 0.02


def test_bad_settings(lorenz_x):
    t, x = lorenz_x
    with pytest.raises(ValueError):
        lyapunov_from_series(t, x, dim=2, k=3)
    with pytest.raises(ValueError):
        lyapunov_from_series(t[::-1], x, dim=3)
    with pytest.raises(ValueError):
        lyapunov_from_series(t, x, dim=3, neighbours=3)
    with pytest.raises(ValueError):
        lyapunov_from_series(t[:50], x[:50], dim=3, lag=16)


def test_plot_writes_png(tmp_path):
    lengths = np.array([10.0, 30.0, 100.0, 300.0])
    est = np.array([[1.2, -0.4, -7.5], [1.0, -0.2, -8.8], [0.9, -0.1, -9.5], [0.92, -0.04, -9.4]])
    path = plot_lyapunov_convergence(lengths, est, tmp_path / "fig15.png", title="Lorenz", reference=LORENZ)
    assert path.is_file() and path.stat().st_size > 1000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
