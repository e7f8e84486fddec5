"""Tests for railsim.contact.conicity (equivalent conicity by Klingel integration)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from scipy.special import ellipk

from railsim.contact.conicity import (
    KlingelOscillation,
    conicity_curve,
    equivalent_conicity,
    klingel_oscillation,
    klingel_wavelength,
    linearised_conicity,
)

R0 = 0.45  # nominal rolling radius [m]
E = 0.75  # half contact-point spacing [m]
Y = np.linspace(-0.01, 0.01, 2001)  # 10 um spacing [m]


def cubic_delta_r(y: np.ndarray, lam: float, kappa: float, offset: float = 0.0) -> np.ndarray:
    """delta_r = 2 (lam y + kappa y^3) + offset [m]."""
    return 2.0 * (lam * y + kappa * y**3) + offset


def duffing_conicity(lam: float, kappa: float, a: float) -> float:
    """Exact conicity of delta_r = 2 (lam y + kappa y^3) (Duffing oscillator, complete elliptic integral).

    y'' + w0^2 (y + eps y^3) = 0, w0^2 = lam/(e r0), eps = kappa/lam, amplitude a:
    period T = 4 K(m) / (w0 sqrt(1 + eps a^2)), m = eps a^2 / (2 (1 + eps a^2)),
    so tan(gamma_e) = e r0 (2 pi/T)^2 = lam (1 + eps a^2) (pi / (2 K(m)))^2.
    """
    ea2 = kappa / lam * a * a
    return lam * (1.0 + ea2) * (math.pi / (2.0 * ellipk(ea2 / (2.0 * (1.0 + ea2))))) ** 2


def ivp_period(rhs_delta_r, y_start: float, y_level: float, x_end: float) -> tuple[float, float]:
    """Independent reference: integrate y'' = -delta_r(y)/(2 e r0) from (y_start, 0) with DOP853.

    Returns the wavelength (distance between two successive downward crossings of
    ``y_level``) and the minimum of y (where y' = 0 going upward) [m].
    """

    def rhs(_x: float, s: np.ndarray) -> list[float]:
        return [s[1], -rhs_delta_r(s[0]) / (2.0 * E * R0)]

    def cross(_x: float, s: np.ndarray) -> float:
        return s[0] - y_level

    def turn_min(_x: float, s: np.ndarray) -> float:
        return s[1]

    cross.direction = -1.0
    turn_min.direction = 1.0
    sol = solve_ivp(
        rhs, (0.0, x_end), [y_start, 0.0], method="DOP853", rtol=1e-12, atol=1e-16, events=(cross, turn_min)
    )
    assert sol.status == 0
    xc = sol.t_events[0]
    assert xc.size >= 2
    return float(xc[1] - xc[0]), float(sol.y_events[1][0][0])


# --- 1, 2: conical tread ------------------------------------------------------------------------------------


@pytest.mark.parametrize("lam", [0.05, 0.2])
@pytest.mark.parametrize("amplitude", [0.001, 0.003, 0.006])
def test_conical_tread_conicity_and_wavelength(lam: float, amplitude: float) -> None:
    dr = 2.0 * lam * Y
    assert equivalent_conicity(Y, dr, amplitude, R0, E) == pytest.approx(lam, rel=1e-9)
    klingel = 2.0 * math.pi * math.sqrt(R0 * E / lam)
    assert klingel_wavelength(Y, dr, amplitude, R0, E) == pytest.approx(klingel, rel=1e-9)
    assert equivalent_conicity(Y, dr, amplitude, R0, E, interpolation="linear") == pytest.approx(lam, rel=1e-9)


def test_conical_tread_non_uniform_grid() -> None:
    rng = np.random.default_rng(1)
    y = np.sort(np.concatenate(([-0.01, 0.0, 0.01], rng.uniform(-0.01, 0.01, 300))))
    for a in (0.0005, 0.003, 0.0095):
        assert equivalent_conicity(y, 0.1 * y, a, R0, E) == pytest.approx(0.05, rel=1e-9)


def test_conicity_independent_of_r0_e_and_wavelength_scaling() -> None:
    dr = cubic_delta_r(Y, 0.1, 1000.0)
    ref = klingel_oscillation(Y, dr, 0.004, R0, E)
    other = klingel_oscillation(Y, dr, 0.004, 0.5, 0.7465)
    assert isinstance(ref, KlingelOscillation)
    assert other.conicity == pytest.approx(ref.conicity, rel=1e-13)
    assert other.wavelength / ref.wavelength == pytest.approx(math.sqrt(0.5 * 0.7465 / (R0 * E)), rel=1e-13)
    # Klingel's formula ties the two outputs together.
    assert ref.conicity == pytest.approx((2.0 * math.pi / ref.wavelength) ** 2 * E * R0, rel=1e-13)


# --- 3: nonlinear odd delta_r ---------------------------------------------------------------------------------


LAM, KAPPA = 0.1, 1000.0  # delta_r = 2 (0.1 y + 1000 y^3): +36 % at 6 mm


def test_cubic_increases_with_amplitude_and_small_amplitude_limit() -> None:
    dr = cubic_delta_r(Y, LAM, KAPPA)
    amps = np.linspace(0.0005, 0.0095, 19)
    curve = conicity_curve(Y, dr, amps, R0, E)
    assert np.all(np.diff(curve) > 0.0)
    assert curve[0] > LAM
    # Lindstedt: tan(gamma_e) = lam + 3/4 kappa a^2 + O(a^4); the O(a^4) term is ~1e-9 relative here.
    a = 1e-4
    small = equivalent_conicity(Y, dr, a, R0, E)
    assert small == pytest.approx(LAM, rel=1e-4)
    assert small == pytest.approx(LAM + 0.75 * KAPPA * a * a, rel=1e-6)
    # Central difference over h = 10 um: lam + kappa h^2.
    assert linearised_conicity(Y, dr) == pytest.approx(LAM + KAPPA * 1e-10, rel=1e-10)


@pytest.mark.parametrize("amplitude", [0.001, 0.003, 0.006, 0.009])
def test_cubic_against_solve_ivp_and_elliptic_integral(amplitude: float) -> None:
    dr = cubic_delta_r(Y, LAM, KAPPA)
    osc = klingel_oscillation(Y, dr, amplitude, R0, E)
    assert osc.y_min == -amplitude and osc.y_max == amplitude
    period, y_min = ivp_period(
        lambda y: cubic_delta_r(y, LAM, KAPPA), amplitude, 0.0, 1.5 * 2.0 * math.pi * math.sqrt(E * R0 / LAM)
    )
    assert y_min == pytest.approx(-amplitude, rel=1e-9)
    assert osc.wavelength == pytest.approx(period, rel=1e-6)
    assert osc.conicity == pytest.approx((2.0 * math.pi / period) ** 2 * E * R0, rel=1e-6)
    assert osc.conicity == pytest.approx(duffing_conicity(LAM, KAPPA, amplitude), rel=1e-8)


def test_linear_and_pchip_interpolation_agree_on_smooth_data() -> None:
    dr = cubic_delta_r(Y, LAM, KAPPA)
    for a in (0.001, 0.005, 0.009):
        pchip = equivalent_conicity(Y, dr, a, R0, E)
        linear = equivalent_conicity(Y, dr, a, R0, E, interpolation="linear")
        assert linear == pytest.approx(pchip, rel=1e-5)


def test_coarse_table_is_still_accurate() -> None:
    y = np.linspace(-0.01, 0.01, 201)
    dr = cubic_delta_r(y, LAM, KAPPA)
    assert equivalent_conicity(y, dr, 0.003, R0, E) == pytest.approx(duffing_conicity(LAM, KAPPA, 0.003), rel=1e-6)


# --- 4: flange-like rise --------------------------------------------------------------------------------------

FLANGE_LAM, FLANGE_SLOPE, FLANGE_Y = 0.05, 1.0, 0.006


def flange_delta_r(y: np.ndarray) -> np.ndarray:
    """delta_r = 2 lam y inside |y| <= 6 mm, plus 2 S (|y| - 6 mm) sign(y) outside [m]."""
    return 2.0 * FLANGE_LAM * y + 2.0 * FLANGE_SLOPE * np.sign(y) * np.maximum(np.abs(y) - FLANGE_Y, 0.0)


def flange_exact_conicity(a: float) -> float:
    """Closed-form conicity of the piecewise-linear flange delta_r for a > 6 mm.

    Inner part: harmonic with w1^2 = 2 lam s; outer part: harmonic with w2^2 = 2 (lam + S) s
    about y_c = S d / (lam + S); s = 1/(2 e r0).  Quarter period = t_inner + t_outer.
    """
    lam, big, d = FLANGE_LAM, FLANGE_SLOPE, FLANGE_Y
    s = 1.0 / (2.0 * E * R0)
    w1, w2 = math.sqrt(2.0 * lam * s), math.sqrt(2.0 * (lam + big) * s)
    inner_amp = math.sqrt((lam * a * a + big * (a - d) ** 2) / lam)
    yc = big * d / (lam + big)
    quarter = math.asin(d / inner_amp) / w1 + math.acos((d - yc) / (a - yc)) / w2
    return (2.0 * math.pi / (4.0 * quarter)) ** 2 * E * R0


def test_flange_like_rise() -> None:
    dr = flange_delta_r(Y)
    inside = equivalent_conicity(Y, dr, 0.003, R0, E)
    assert inside == pytest.approx(FLANGE_LAM, rel=1e-9)
    outside = equivalent_conicity(Y, dr, 0.008, R0, E)
    assert outside > 1.5 * FLANGE_LAM
    # Piecewise-linear data: the linear interpolant is exact; PCHIP rounds the kink within one 10 um cell.
    exact = flange_exact_conicity(0.008)
    assert equivalent_conicity(Y, dr, 0.008, R0, E, interpolation="linear") == pytest.approx(exact, rel=1e-9)
    assert outside == pytest.approx(exact, rel=1e-4)
    curve = conicity_curve(Y, dr, [0.002, 0.004, 0.0059, 0.007, 0.008, 0.009], R0, E)
    assert curve[:3] == pytest.approx(FLANGE_LAM, rel=1e-9)
    assert np.all(np.diff(curve[2:]) > 0.0)
    # Touching the kink: exact with linear interpolation; PCHIP's rounded kink (monotone, but below the
    # chord in the last 10 um cell) lowers it by ~1e-5 relative.
    at_kink = conicity_curve(Y, dr, [0.006], R0, E, interpolation="linear")[0]
    assert at_kink == pytest.approx(FLANGE_LAM, rel=1e-9)
    assert equivalent_conicity(Y, dr, 0.006, R0, E) == pytest.approx(FLANGE_LAM, rel=1e-4)


# --- 5: errors ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("y", "dr", "amplitude", "match"),
    [
        (Y, 0.1 * Y, 0.0105, "exceeds the y table"),
        (Y, 0.1 * Y, 0.0, "amplitude must be finite and positive"),
        (Y, 0.1 * Y, float("nan"), "amplitude must be finite and positive"),
        (Y, -0.1 * Y, 0.003, "does not restore"),
        (Y, 0.0 * Y, 0.003, "does not restore"),
        (Y, 0.1 * Y + 0.01, 0.003, "no periodic orbit"),
        (Y[::-1], 0.1 * Y, 0.003, "strictly increasing"),
        (np.r_[Y[:10], Y[9:]], np.r_[0.1 * Y[:10], 0.1 * Y[9:]], 0.003, "strictly increasing"),
        (Y, np.where(Y > 0.005, np.nan, 0.1 * Y), 0.003, "finite"),
        (Y, 0.1 * Y[:-1], 0.003, "same length"),
    ],
)
def test_errors(y: np.ndarray, dr: np.ndarray, amplitude: float, match: str) -> None:
    with pytest.raises(ValueError, match=match) as info:
        equivalent_conicity(y, dr, amplitude, R0, E)
    assert "\n" not in str(info.value)


def test_amplitude_beyond_table_on_one_side() -> None:
    y = np.linspace(-0.005, 0.02, 2501)
    with pytest.raises(ValueError, match="no periodic orbit") as info:
        equivalent_conicity(y, 0.1 * y, 0.006, R0, E)
    assert "\n" not in str(info.value)
    assert equivalent_conicity(y, 0.1 * y, 0.005, R0, E) == pytest.approx(0.05, rel=1e-9)


def test_other_argument_errors() -> None:
    with pytest.raises(ValueError, match="r0 must be finite and positive"):
        equivalent_conicity(Y, 0.1 * Y, 0.003, -0.45, E)
    with pytest.raises(ValueError, match="e must be finite and positive"):
        klingel_wavelength(Y, 0.1 * Y, 0.003, R0, float("inf"))
    with pytest.raises(ValueError, match="interpolation"):
        equivalent_conicity(Y, 0.1 * Y, 0.003, R0, E, interpolation="cubic")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="exceeds the y table"):
        conicity_curve(Y, 0.1 * Y, [0.003, 0.02], R0, E)


def test_potential_barrier_and_motion_over_it() -> None:
    # Negative slope at the centre (double well): small orbits are trapped off-centre.
    y = np.linspace(-0.015, 0.015, 3001)
    lam, kappa = 0.05, 1000.0
    dr = 2.0 * (-lam * y + kappa * y**3)
    with pytest.raises(ValueError, match="does not restore"):
        equivalent_conicity(y, dr, 0.005, R0, E)  # delta_r(5 mm) < 0
    with pytest.raises(ValueError, match="potential barrier") as info:
        equivalent_conicity(y, dr, 0.0085, R0, E)  # W(a) < W(0): cannot pass y = 0
    assert "\n" not in str(info.value)
    a = 0.012
    period, y_min = ivp_period(lambda v: 2.0 * (-lam * v + kappa * v**3), a, 0.0, 40.0)
    assert y_min == pytest.approx(-a, rel=1e-9)
    assert klingel_wavelength(y, dr, a, R0, E) == pytest.approx(period, rel=1e-6)


# --- 6: non-odd delta_r ---------------------------------------------------------------------------------------


def test_offset_linear_delta_r_oscillates_about_rolling_line() -> None:
    lam, offset = 0.05, 4e-5
    shift = -offset / (2.0 * lam)  # equilibrium (rolling line) at -0.4 mm
    for a in (0.001, 0.003, 0.006):
        osc = klingel_oscillation(Y, 2.0 * lam * Y + offset, a, R0, E)
        assert osc.conicity == pytest.approx(lam, rel=1e-9)
        assert osc.y_min == pytest.approx(shift - a, abs=1e-12)
        assert osc.y_max == pytest.approx(shift + a, abs=1e-12)


@pytest.mark.parametrize("y_start", [0.0025, 0.0055])
def test_offset_cubic_delta_r_against_solve_ivp(y_start: float) -> None:
    offset = 4e-5
    dr = cubic_delta_r(Y, LAM, KAPPA, offset)
    y_eq = brentq(lambda v: cubic_delta_r(v, LAM, KAPPA, offset), -0.005, 0.005)
    period, y_min = ivp_period(
        lambda v: cubic_delta_r(v, LAM, KAPPA, offset), y_start, y_eq, 2.5 * 2.0 * math.pi * math.sqrt(E * R0 / LAM)
    )
    amplitude = 0.5 * (y_start - y_min)
    osc = klingel_oscillation(Y, dr, amplitude, R0, E)
    assert osc.y_max == pytest.approx(y_start, abs=1e-10)
    assert osc.y_min == pytest.approx(y_min, abs=1e-10)
    assert osc.wavelength == pytest.approx(period, rel=1e-6)
    # Finite, and close to the odd delta_r of the same amplitude.
    odd = equivalent_conicity(Y, cubic_delta_r(Y, LAM, KAPPA), amplitude, R0, E)
    assert math.isfinite(osc.conicity)
    assert osc.conicity == pytest.approx(odd, rel=1e-2)
    assert osc.conicity > odd  # the shifted orbit reaches further into the hardening side


# --- linearised conicity, curve, performance ------------------------------------------------------------------


def test_linearised_conicity() -> None:
    assert linearised_conicity(Y, 0.4 * Y) == pytest.approx(0.2, rel=1e-12)
    y_even = np.linspace(-0.01, 0.01, 2000)  # 0 is not a table point
    assert linearised_conicity(y_even, 0.1 * y_even) == pytest.approx(0.05, rel=1e-12)
    dr = cubic_delta_r(Y, LAM, KAPPA)
    assert linearised_conicity(Y, dr, step=0.001) == pytest.approx(LAM + KAPPA * 1e-6, rel=1e-6)
    with pytest.raises(ValueError, match="straddle 0"):
        linearised_conicity(np.linspace(0.0, 0.01, 11), np.linspace(0.0, 0.001, 11))
    with pytest.raises(ValueError, match="beyond the y table"):
        linearised_conicity(Y, dr, step=0.02)


def test_conicity_curve_matches_single_calls() -> None:
    dr = cubic_delta_r(Y, LAM, KAPPA, 1e-5)
    amps = np.array([[0.001, 0.002], [0.004, 0.008]])
    curve = conicity_curve(Y, dr, amps, R0, E)
    assert curve.shape == amps.shape
    for idx, a in np.ndenumerate(amps):
        assert curve[idx] == equivalent_conicity(Y, dr, float(a), R0, E)
