"""Forced-periodic or quasi-periodic: the synchronous split of a periodically forced response.

Known answers:
- a damped linear oscillator q'' + 2ζω0 q' + ω0² q = F cos(Ωt) settles on the
  forced response alone, of amplitude F / √((ω0² − Ω²)² + (2ζω0Ω)²): its
  synchronous average is the whole motion and the residual vanishes;
- a van der Pol oscillator x'' − μ(1 − x²)x' + x = A cos(Ωt) (μ = 1: free
  period 6.6632868, f0 = 0.1500761 Hz, amplitude ≈ 2) forced weakly and away
  from its resonance tongues keeps its limit cycle beside the forced part: a
  2-torus, the stroboscopic samples fill a closed curve of the size of the
  limit cycle and the residual oscillates near f0;
- inside the 1:1 tongue (Ω = 1.0, A = 0.5) it is entrained: one periodic
  orbit of the forcing period, a fixed stroboscopic point;
- for a sampled signal p(t) + A sin(2π f_u t + φ) with p of period P, over K
  whole periods, the synchronous average removes p exactly and leaves
  r = A Im(e^{iθ_m}(e^{2πi f_u kP} − c_K)), so the self-excited amplitude
  obeys, exactly,
  a² = A² [(1 − |c_K|²) − Re(S_M (c₂ − c_K²))],
  c_K = mean_k e^{2πi f_u kP}, c₂ = mean_k e^{4πi f_u kP},
  S_M = mean_m e^{2iθ_m}, θ_m = 2π f_u m h + φ; S_M turns with e^{2iφ}, so the
  mean of a² over φ and φ + π/2 is A²(1 − |c_K|²) — the docstring's
  A·√(1 − |c_K|²) exactly in this phase mean, and within O(1/K) for one phase.
"""

from __future__ import annotations

import numpy as np
import pytest

import modelgen
from railsim.analysis.forced import (
    classify_response,
    self_excited_amplitude,
    stroboscopic_samples,
    synchronous_split,
)
from railsim.analysis.signals import crossing_frequency

VDP_FREE_PERIOD = 6.6632868  # van der Pol, μ = 1
N_PER_PERIOD = 200  # RK4 steps (and output samples) per forcing period


@pytest.fixture(scope="module")
def oscillator(build_cache):
    """One model for both systems: x'' = (mu − nu x²) x' − w0² x + F cos(W t).

    mu = −2ζω0, nu = 0: the damped linear oscillator; mu = nu = μ, w0 = 1: van der Pol.
    """
    return modelgen.build_ode(
        "forced_response_osc",
        ["x", "v"],
        ["v", "(mu - nu*x^2)*v - w0^2*x + F*cos(W*t)"],
        {"mu": 1.0, "nu": 1.0, "w0": 1.0, "F": 0.0, "W": 1.0},
    )


def _forced_run(model, n_transient: int, n_keep: int, x0) -> tuple[np.ndarray, np.ndarray, float]:
    """RK4 with N_PER_PERIOD steps per forcing period; the record after ``n_transient`` periods."""
    period = 2 * np.pi / model.params["W"]
    n = N_PER_PERIOD * (n_transient + n_keep)
    t, X, taken = model.core.rk4(0.0, np.asarray(x0, dtype=float), period / N_PER_PERIOD, n, 1, p=model.p)
    assert taken == n
    k0 = N_PER_PERIOD * n_transient
    return t[k0:], X[k0:], period


def _vdp(model, A: float, W: float):
    """The forced van der Pol oscillator with forcing amplitude ``A`` and frequency ``W``."""
    return model.with_params(mu=1.0, nu=1.0, w0=1.0, F=A, W=W)


def test_damped_linear_oscillator_is_forced_periodic_with_the_exact_amplitude(oscillator):
    """ζ = 0.05, ω0 = 1, Ω = 1.3, F = 1: amplitude 1/√(0.69² + 0.13²) = 1.424218.

    After 70 periods (e^{−ζω0 t} ≈ 5e-8) the ratio is ~1e-8, the strobe spread
    ~3e-8 and the forced part matches the amplitude to ~2e-8.  Over the first
    30 periods the decaying free oscillation (at ω_d, incommensurate with Ω)
    is still in the record and makes it look quasi-periodic (ratio ≈ 0.25).
    """
    zeta, w0, F, W = 0.05, 1.0, 1.0, 1.3
    oscillator = oscillator.with_params(mu=-2 * zeta * w0, nu=0.0, w0=w0, F=F, W=W)
    exact = F / np.sqrt((w0**2 - W**2) ** 2 + (2 * zeta * w0 * W) ** 2)

    t, X, P = _forced_run(oscillator, 70, 30, [0.0, 0.0])
    r = classify_response(t, X[:, 0], P)
    assert r.verdict == "forced-periodic" and not r.quasi_periodic
    assert r.periods == 30
    assert r.ratio < 1e-3
    assert r.strobe_spread[0] < 1e-6 * exact
    assert np.isnan(r.self_frequency)

    _, forced, rest = synchronous_split(t, X[:, 0], P)
    amplitude = np.sqrt(2.0) * np.std(forced)  # a sampled sine over whole periods: √2·RMS is its amplitude
    assert amplitude == pytest.approx(exact, rel=5e-3)
    assert r.total[0] == pytest.approx(exact, rel=5e-3)
    assert np.max(np.abs(rest)) < 1e-3 * exact

    # the unsettled record: the transient is a self-excited-looking component
    t, X, P = _forced_run(oscillator, 0, 30, [0.0, 0.0])
    early = classify_response(t, X[:, 0], P)
    assert early.verdict == "quasi-periodic" and early.ratio > 0.1


def test_van_der_pol_away_from_lock_in_is_quasi_periodic(oscillator):
    """μ = 1, A = 0.2, Ω = 1.53 (f_a/f0 ≈ 1.62, near the golden mean): a 2-torus.

    Measured: free f0 = 0.150076 Hz; ratio ≈ 0.999; self_frequency ≈ 1.0006 f0;
    strobe spread ≈ 2.00 against a self-excited amplitude ≈ 2.02; the strobe
    samples never return within 1.4 after q ≤ 6 periods (no p:q locking) and
    go round the curve with angular gaps < 0.25 rad.
    """
    oscillator = _vdp(oscillator, A=0.0, W=1.0)
    dt = 0.01
    t, X, _ = oscillator.core.rk4(0.0, np.array([2.0, 0.0]), dt, 30_000, 1, p=oscillator.p)
    f0 = crossing_frequency(t[10_000:], X[10_000:, 0])
    assert f0 == pytest.approx(1 / VDP_FREE_PERIOD, rel=1e-4)

    A, W = 0.2, 1.53
    oscillator = _vdp(oscillator, A=A, W=W)
    t, X, P = _forced_run(oscillator, 15, 60, [2.0, 0.0])
    r = classify_response(t, X[:, 0], P)
    assert r.verdict == "quasi-periodic" and r.quasi_periodic
    assert r.periods == 60
    assert r.ratio > 0.9  # far above the threshold 0.05
    assert r.self_frequency == pytest.approx(f0, rel=0.02)
    # the stroboscopic samples lie on a closed curve the size of the limit cycle
    assert 0.8 < r.strobe_spread[0] / r.self_excited[0] < 1.2
    assert self_excited_amplitude(t, X[:, 0], P) == pytest.approx(r.self_excited[0], rel=1e-12)

    # not entrained: no p:q lock with q ≤ 6 (a locked orbit returns after q periods) ...
    s = stroboscopic_samples(t, X, P)
    assert s.shape == (61, 2)
    for q in range(1, 7):
        assert np.max(np.abs(s[q:, 0] - s[:-q, 0])) > 0.45 * r.strobe_spread[0]
    # ... and the 61 points go round the whole curve in the (x, v) plane
    angle = np.sort(np.arctan2(s[:, 1] - s[:, 1].mean(), s[:, 0] - s[:, 0].mean()))
    gaps = np.diff(np.concatenate([angle, [angle[0] + 2 * np.pi]]))
    assert gaps.max() < 0.6


def test_van_der_pol_inside_the_one_to_one_tongue_is_forced_periodic(oscillator):
    """μ = 1, Ω = 1.0 (1.06 ω0): A = 0.5 locks 1:1, A = 0.1 does not.

    Measured (after 30 periods, 40 kept): A = 0.5 ratio ≈ 1e-10, strobe
    spread ≈ 2e-10 in both x and v, the response's crossing frequency is f_a;
    A = 0.1 ratio ≈ 0.97, a quasi-periodic drift past the tongue's edge.
    """
    W = 1.0
    oscillator = _vdp(oscillator, A=0.5, W=W)
    t, X, P = _forced_run(oscillator, 30, 40, [2.0, 0.0])
    r = classify_response(t, X, P)
    assert r.verdict == "forced-periodic"
    assert r.ratio < 1e-6
    assert r.self_excited.shape == (2,) and np.all(r.strobe_spread < 1e-6)
    assert np.all(r.total > 2.0)  # the entrained limit cycle, not a small forced motion
    # entrained: the motion runs at the forcing frequency
    assert crossing_frequency(t, X[:, 0]) == pytest.approx(1 / P, rel=1e-6)

    oscillator = _vdp(oscillator, A=0.1, W=W)
    t, X, P = _forced_run(oscillator, 30, 40, [2.0, 0.0])
    weak = classify_response(t, X, P)
    assert weak.verdict == "quasi-periodic" and weak.ratio > 0.5


def _exact_self_amplitude_sq(A, fu, P, M, K, phi):
    """A²[(1 − |c_K|²) − Re(S_M(c₂ − c_K²))] (see the module docstring)."""
    k = np.arange(K)
    m = np.arange(M)
    c = np.mean(np.exp(2j * np.pi * fu * k * P))
    c2 = np.mean(np.exp(4j * np.pi * fu * k * P))
    S = np.mean(np.exp(2j * (2 * np.pi * fu * m * P / M + phi)))
    return A**2 * ((1 - abs(c) ** 2) - np.real(S * (c2 - c**2))), c


@pytest.mark.parametrize("fu", [np.sqrt(2.0), 1.0 + (np.sqrt(5.0) - 1) / 40])
def test_synchronous_split_of_a_synthetic_signal_is_exact(fu):
    """P = 1 s, 64 samples per period, K = 40 periods, harmonics 1–3 of f_a plus A sin(2π f_u t + φ).

    f_u = √2 (|c_K| ≈ 0.02) and f_u = 1.0309 (within f_a/K of 1:1, |c_K| ≈ 0.17).
    The forced part is p + A Im(e^{iθ_m} c_K) to 1e-12, the self-excited
    amplitude obeys the exact formula to 1e-9, its mean over φ, φ + π/2 is
    A²(1 − |c_K|²); for one phase the docstring's A√(1 − |c_K|²) is off by
    O(1/K) only (measured 4e-4 to 6e-4).
    """
    P, M, K, A = 1.0, 64, 40, 0.7
    h = P / M
    t = np.arange(K * M + 1) * h
    periodic = (
        1.0 + 0.5 * np.cos(2 * np.pi * t / P) + 0.3 * np.sin(4 * np.pi * t / P + 0.4) - 0.2 * np.cos(6 * np.pi * t / P)
    )

    squares = []
    for phi in (0.3, 0.3 + np.pi / 2):
        x = periodic + A * np.sin(2 * np.pi * fu * t + phi)
        tw, forced, rest = synchronous_split(t, x, P)
        assert tw.size == K * M and forced.shape == rest.shape == (K * M,)
        np.testing.assert_allclose(forced + rest, x[: K * M], rtol=0, atol=1e-15)

        exact_sq, c = _exact_self_amplitude_sq(A, fu, P, M, K, phi)
        theta = np.tile(2 * np.pi * fu * np.arange(M) * h + phi, K)  # the phase at each sample's m
        np.testing.assert_allclose(forced, periodic[: K * M] + A * np.imag(np.exp(1j * theta) * c), rtol=0, atol=1e-12)

        a = self_excited_amplitude(t, x, P)
        assert a**2 == pytest.approx(exact_sq, rel=1e-9)
        assert a == pytest.approx(A * np.sqrt(1 - abs(c) ** 2), rel=1 / K)  # the docstring's approximation
        squares.append(a**2)

    assert abs(squares[0] - squares[1]) > 1e-4 * A**2  # ... which is not exact for one phase
    assert np.mean(squares) == pytest.approx(A**2 * (1 - abs(c) ** 2), rel=1e-9)


def test_records_that_do_not_fit_the_period_are_refused():
    """The period must be a whole number of samples and the record at least two periods."""
    t = np.arange(100) * 0.3
    x = np.sin(2 * np.pi * t)
    with pytest.raises(ValueError, match=r"sample spacing 0\.3 s does not divide the forcing period 1 s"):
        classify_response(t, x, 1.0)
    with pytest.raises(ValueError, match="does not divide the forcing period"):
        synchronous_split(np.arange(50) * 0.01, np.zeros(50), 0.0255)

    t = np.arange(16) * 0.1  # 1.5 periods of 1 s
    with pytest.raises(ValueError, match="fewer than two forcing periods"):
        classify_response(t, np.sin(2 * np.pi * t), 1.0)
    with pytest.raises(ValueError, match="fewer than two forcing periods"):
        stroboscopic_samples(t, np.sin(2 * np.pi * t), 1.0)
    # exactly two periods are enough
    t = np.arange(21) * 0.1
    assert classify_response(t, np.sin(2 * np.pi * t), 1.0).periods == 2
