"""Linear stability: Wickens' wheelset, a Hopf normal form, and the vehicle's critical speed."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO, SPECS

import modelgen
import railsim
from modelgen.generated import runtime_values
from railsim.contact.tables import conical_table
from railsim.model.vehicle import VehicleModel, vehicle_library
from railsim.stability.linear import NoCrossingError, critical_value, eigen_analysis, eigen_sweep, linear_critical_speed

RAILSIM = str(Path(sys.executable).parent / "railsim")
SINGLE = SPECS / "single_wheelset.toml"


@pytest.fixture(scope="module")
def wheelset(build_cache):
    """The single wheelset on springs (no contact table: each test gives its own)."""
    return VehicleModel(vehicle_library(SINGLE), runtime_values(SINGLE))


def test_a_model_without_its_contact_table_refuses_to_run(wheelset):
    with pytest.raises(RuntimeError, match="has not been set"):
        wheelset.rhs(0.0, np.zeros(6))
    with pytest.raises(RuntimeError, match="has not been set"):
        wheelset.jacobian(0.0, np.zeros(6))


def _wickens_setup(model, lam: float):
    """The wheelset with large, linear, equal creep coefficients without spin terms, and Wickens' critical speed."""
    # creep 1e4 x stiffer, no saturation, no gyroscopics
    model = model.with_params(E_mod=2.1e15, mu=1e6, I_wy=1e-3)
    p = model.params
    tab = conical_table(lam, r0=p["r_0"], a0=p["a_0"], normal_load=p["N_0"], poisson=p["nu"])
    for side in "LR":
        tab.channels[f"C11_{side}"][:] = tab.channels[f"C22_{side}"]  # Wickens: f11 = f22
        tab.channels[f"C23_{side}"][:] = 0.0
        tab.channels[f"C33_{side}"][:] = 0.0
    model = model.with_contact(tab)
    ky, kpsi, l0, r0 = 2 * p["K_y"], 2 * p["K_x"] * p["d_w"] ** 2, p["a_0"], p["r_0"]
    return model, float(np.sqrt((r0 * l0 / lam) * (kpsi + l0**2 * ky) / (p["I_wz"] + p["M_w"] * l0**2)))


@pytest.mark.parametrize("lam", [0.01, 0.02])
def test_wheelset_on_springs_hunts_at_wickens_speed(wheelset, lam):
    wheelset, v_wickens = _wickens_setup(wheelset, lam)
    v_c = critical_value(wheelset, "V", 0.5 * v_wickens, 2 * v_wickens, x_eq=np.zeros(6))
    assert v_c == pytest.approx(v_wickens, rel=0.01)
    # the mode that loses stability is the kinematic oscillation, omega = V sqrt(lambda/(r0 l0))
    wheelset = wheelset.with_params(V=v_c)
    p = eigen_analysis(wheelset, np.zeros(6))
    omega_k = v_c * np.sqrt(lam / (wheelset.params["r_0"] * wheelset.params["a_0"]))
    assert abs(p.eigenvalues[0].imag) == pytest.approx(omega_k, rel=0.05)


def test_free_wheelset_is_unstable_at_every_speed(build_cache):
    """No springs: the kinematic oscillation grows at every running speed.

    (Below about 8 m/s the lateral creepage from the roll rate, ẏ λ r0/(a0 V),
    which the classical analysis leaves out, damps it slightly.)
    """
    model = VehicleModel(vehicle_library(SINGLE), runtime_values(SINGLE))
    model = model.with_contact(
        conical_table(0.05, r0=model.params["r_0"], a0=model.params["a_0"], normal_load=model.params["N_0"])
    ).with_params(K_x=0.0, K_y=0.0)
    sweep = eigen_sweep(model, "V", [10.0, 30.0, 50.0, 150.0, 400.0], x_eq=np.zeros(6))
    assert np.all(sweep.max_real() > 0)


def test_spin_angle_is_excluded_as_structurally_neutral(wheelset):
    wheelset, _ = _wickens_setup(wheelset, 0.02)
    p = eigen_analysis(wheelset, np.zeros(6))
    assert p.neutral == ["beta_w"] and "beta_w" not in p.states
    assert np.all(np.abs(p.eigenvalues) > 1e-6)


def _hopf(mu0: float):
    """The normal form of a Hopf bifurcation at mu = mu0 with frequency omega = 2 rad/s."""
    return modelgen.build_ode(
        "hopf_normal_form",
        ["x", "y"],
        ["(mu - mu0)*x - omega*y + x*(x^2 + y^2)", "omega*x + (mu - mu0)*y + y*(x^2 + y^2)"],
        {"mu": 0.0, "mu0": mu0, "omega": 2.0},
    )


def test_critical_value_finds_a_known_hopf_point(build_cache):
    mu0 = 0.3
    hopf = _hopf(mu0)
    assert critical_value(hopf, "mu", -1.0, 1.0, x_eq=np.zeros(2), xtol=1e-12) == pytest.approx(mu0, abs=1e-6)
    sweep = eigen_sweep(hopf, "mu", np.linspace(-1, 1, 9), x_eq=np.zeros(2))
    np.testing.assert_allclose(sweep.track(0).imag, 2.0, atol=1e-12)  # tracked, frequency omega


def test_critical_value_extends_by_doubling(build_cache):
    mu0 = 0.3
    hopf = _hopf(mu0)
    x0 = np.zeros(2)
    with pytest.raises(NoCrossingError):
        critical_value(hopf, "mu", -1.0, -0.5, x_eq=x0)
    assert critical_value(hopf, "mu", -1.0, -0.5, x_eq=x0, extend_to=5.0, xtol=1e-12) == pytest.approx(mu0, abs=1e-9)
    with pytest.raises(NoCrossingError) as err:
        critical_value(hopf, "mu", -1.0, -0.8, x_eq=x0, extend_to=0.0)
    assert err.value.hi == pytest.approx(0.0)  # searched to the limit, exactly


@pytest.fixture(scope="module")
def vehicle_critical():
    model = railsim.load_vehicle(aero="none")
    return model, linear_critical_speed(model, v_min=300 / 3.6, v_max=1500 / 3.6)


def test_vehicle_mode_crosses_at_the_reported_critical_speed(vehicle_critical):
    model, crit = vehicle_critical
    at = eigen_analysis(model.with_params(V=crit.speed), crit.point.x_eq)
    assert at.eigenvalues.real.max() == pytest.approx(0.0, abs=1e-3)
    assert crit.point.eigenvalues.real.max() > 0  # just above it, the mode is unstable
    below = eigen_analysis(model.with_params(V=crit.speed - 2.0 / 3.6), crit.point.x_eq)
    assert below.eigenvalues.real.max() < 0
    # the README's centred figure, 1143.5 km/h and 20.40 Hz (measured 1143.48 km/h, 20.400 Hz): Brent brackets the
    # crossing to 0.05 km/h, the README prints 0.1 km/h and 0.01 Hz; the front wheelset leads the mode
    assert 3.6 * crit.speed == pytest.approx(1143.5, abs=0.1)
    assert crit.frequency_hz == pytest.approx(20.40, abs=0.01)
    assert "y_w1" in crit.mode


@pytest.mark.slow
def test_stability_cli_json():
    r = subprocess.run(
        [RAILSIM, "stability", "--aero", "none", "--speeds", "800:1400:100", "--json"],
        capture_output=True,
        text=True,
        cwd=REPO,
        env=os.environ,
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    # the README's 1143.5 km/h, 20.40 Hz (measured 1143.50 km/h from this sweep's bracket, 20.400 Hz)
    assert d["linear_critical_speed_kmh"] == pytest.approx(1143.5, abs=0.1)
    assert d["frequency_hz"] == pytest.approx(20.40, abs=0.01) and "y_w1" in d["mode"]
    assert len(d["sweep"]) == 7 and {"speed_kmh", "max_real", "damping_ratio"} <= set(d["sweep"][0])


def test_steady_crosswind_shifts_the_equilibrium_and_lowers_the_critical_speed(vehicle_critical):
    """Under the steady crosswind the wheelsets are pushed towards the contact-point jump of new S1002/60E1
    (y ≈ 0.2 mm, two-point contact), where the linearised contact stiffens abruptly: the linear
    critical speed falls from the centred value to the speed at which a wheelset's shift reaches the jump."""
    _, centred = vehicle_critical
    model = railsim.load_vehicle(aero="steady")
    crit = linear_critical_speed(model, v_min=300 / 3.6, v_max=1500 / 3.6)
    # the README's 321.5 km/h (measured 321.54 here, 321.55 by the CLI's sweep; Brent to 0.05 km/h)
    assert 3.6 * crit.speed == pytest.approx(321.5, abs=0.1)
    assert crit.speed < 0.3 * centred.speed
    x = crit.point.x_eq
    # the car body leans with the wind: 7.57 mm measured (a regression value, to 2 %)
    assert x[model.state_index("y_c")] == pytest.approx(7.57e-3, rel=0.02)
    shifts = np.abs([x[model.state_index(f"y_w{i}")] for i in range(1, 5)])
    # the rear wheelset sits within one table interval (0.01 mm) of the jump at 0.205 mm (measured 0.2001 mm)
    assert int(np.argmax(shifts)) == 3 and abs(shifts.max() - 0.205e-3) <= 0.01e-3
    # and its mode goes unstable: 23.06 Hz here, 23.19 Hz at the CLI's bracket 0.01 km/h away (on the jump's steep
    # table the frequency moves fast with the linearisation point), above the centred 20.40 Hz
    assert crit.frequency_hz == pytest.approx(23.1, abs=0.2) and "psi_w4" in crit.mode


@pytest.mark.slow
def test_parameter_changes_move_the_critical_speed_without_recompiling(vehicle_critical):
    model, base = vehicle_critical
    fingerprint = model.fingerprint
    softer_model = model.with_params(K_px=0.5 * 1.068e7)  # softer primary longitudinal stiffness (paper, Table 4)
    softer = linear_critical_speed(softer_model, v_min=300 / 3.6, v_max=1500 / 3.6)
    assert model.params["K_px"] == 1.068e7  # the model itself is unchanged
    assert abs(softer.speed - base.speed) > 5 / 3.6
    assert softer_model.fingerprint == model.fingerprint == fingerprint
    r = subprocess.run(
        [RAILSIM, "stability", "--aero", "none", "--speeds", "300:1400:50", "--json", "--param", "K_px=5.34e6"],
        capture_output=True,
        text=True,
        cwd=REPO,
        env=os.environ,
    )
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["linear_critical_speed_kmh"] == pytest.approx(3.6 * softer.speed, abs=0.2), out["note"]
