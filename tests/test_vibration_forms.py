"""Vibration forms of harmonic components (railsim.analysis.vibration_forms; paper Sect. 3.3, Figs. 16–20)."""

from __future__ import annotations

import functools

import numpy as np
import pytest

import railsim
from railsim.analysis import (
    VibrationForm,
    compare_forms,
    format_comparison,
    modal_assurance,
    peak_frequency,
    steady_unsteady_forms,
    vibration_form,
)
from railsim.analysis.vibration_forms import wrap_degrees
from railsim.model.state_roles import StateRoles, state_roles, vehicle_dofs
from railsim.running.simulate import SimulationResult

NAMES = ("y_w1", "y_w3", "y_f1", "psi_w1", "phi_c")
AMPS = np.array([4e-3, 1.5e-3, 3e-3, 2e-3, 0.4e-3])  # [m] and [rad]
PHASES = np.radians([30.0, -150.0, 100.0, 179.0, -60.0])
UNITS = ("m", "m", "m", "rad", "rad")
F0 = 20.8317  # [Hz], between FFT bins of the 20 s record


def _synthetic(duration=20.0, t0=5.0, fs=1000.0, noise=4e-5, seed=1):
    """Columns A cos(2π F0 t + α) + a 1 Hz and a 2 F0 component + offset + white noise σ = 0.1 min A, t from t0."""
    rng = np.random.default_rng(seed)
    t = t0 + np.arange(round(fs * duration)) / fs
    X = np.empty((t.size, len(NAMES)))
    for j, (a, ph) in enumerate(zip(AMPS, PHASES)):
        X[:, j] = (
            2e-3
            + a * np.cos(2 * np.pi * F0 * t + ph)
            + 0.8 * a * np.cos(2 * np.pi * 1.0 * t + 0.3 * j)
            + 0.1 * a * np.cos(2 * np.pi * 2 * F0 * t - j)
            + noise * rng.standard_normal(t.size)
        )
    return t, X


def _angle_error_deg(a, b):
    return np.abs(wrap_degrees(np.degrees(np.asarray(a) - np.asarray(b))))


@pytest.mark.parametrize("method", ["hann", "lstsq"])
def test_amplitudes_and_phases_of_a_synthetic_form(method):
    t, X = _synthetic()
    also = [1.0, 2 * F0] if method == "lstsq" else ()
    kw = {"refine_on": "y_w1", "width": 0.1, "method": method, "also": also}
    form = vibration_form(t, X, NAMES, F0 + 0.02, states=_paper_roles(), **kw)
    assert form.frequency == pytest.approx(F0, abs=1e-4)  # refined once, 0.4 bin off to start with
    np.testing.assert_allclose(form.amplitude, AMPS, rtol=0.01)
    assert _angle_error_deg(form.phase, PHASES).max() < 1.0  # referred to t = 0 although t starts at 5 s
    assert list(form.numbers) == [1, 3, 5, 8, 16]  # the paper's, from the vehicle's state roles
    assert list(form.rotation) == [False, False, False, True, True]
    bare = vibration_form(t, X, NAMES, F0 + 0.02, units=UNITS, **kw)  # arrays without their model
    np.testing.assert_array_equal(bare.amplitude, form.amplitude)
    assert list(bare.rotation) == list(form.rotation) and set(bare.numbers) == {None}


def test_hann_form_is_the_peak_frequency_estimate_on_the_reference_dof():
    t, X = _synthetic()
    f, a, ph = peak_frequency(t, X[:, 0], F0)
    form = vibration_form(t, X, NAMES, F0, refine_on="y_w1", states=_paper_roles())
    assert form.frequency == f
    assert form.amplitude_of("y_w1") == pytest.approx(a, rel=1e-12)
    assert form.phase_of(1) == pytest.approx(ph, abs=1e-12)


def test_a_result_and_its_window_give_the_same_form_as_the_arrays():
    t, X = _synthetic(duration=30.0, t0=0.0)
    roles = StateRoles.plain(NAMES, UNITS)
    res = SimulationResult(t=t, x=X, state_names=list(NAMES), status="ok", message="", roles=roles)
    from_result = vibration_form(None, res, ["y_f1", "psi_w1"], F0, window=10.0)
    sel = t >= t[-1] - 10.0
    from_arrays = vibration_form(t[sel], X[sel][:, [2, 3]], ["y_f1", "psi_w1"], F0, units=("m", "rad"))
    np.testing.assert_allclose(from_result.amplitude, from_arrays.amplitude, rtol=1e-12)
    np.testing.assert_allclose(from_result.phase, from_arrays.phase, atol=1e-12)
    with pytest.raises(ValueError, match="uniformly"):
        vibration_form(t[::-1], X, NAMES, F0, units=UNITS)
    with pytest.raises(ValueError, match="columns"):
        vibration_form(t, X[:, :2], NAMES, F0, units=UNITS)
    with pytest.raises(ValueError, match="units="):
        vibration_form(t, X, NAMES, F0)  # samples of no model: their units are not guessed from the names


@functools.cache
def _paper_roles() -> StateRoles:
    """The state roles of the paper vehicle (units, the paper's numbering of the 17 DOFs)."""
    return state_roles(railsim.load_vehicle(aero="none"))


def _form(amp, phase_deg, names=NAMES, f=2.0, label=""):
    roles, numbering = _paper_roles(), vehicle_dofs(_paper_roles())
    return VibrationForm(
        names=names,
        frequency=f,
        amplitude=np.asarray(amp),
        phase=np.radians(phase_deg),
        label=label,
        units=tuple(roles.unit(n) for n in names),
        numbers=tuple(numbering.index(n) + 1 for n in names),
    )


def test_normalisation_follows_the_paper():
    # largest translation y_f1 (A_5 in the paper), largest rotation psi_w1; phases relative to y_f1
    form = _form([2.0, 1.0, 4.0, 0.5, 0.25], [170.0, 0.0, -170.0, 10.0, 180.0])
    n = form.normalised()
    np.testing.assert_allclose(n.amplitude, [0.5, 0.25, 1.0, 1.0, 0.5])
    # 170 − (−170) = 340 → −20; 0 − (−170) = 170; 10 + 170 = 180; 180 + 170 = 350 → −10
    np.testing.assert_allclose(n.phase_deg, [-20.0, 170.0, 0.0, 180.0, -10.0], atol=1e-9)
    assert n.normalisation["translation"] == ("y_f1", 4.0)
    assert n.normalisation["rotation"] == ("psi_w1", 0.5)
    assert n.normalisation["phase"][0] == "y_f1"
    # Fig. 17: another form's reference amplitudes (floats) and this form's own y_w1 phase (DOF number 1)
    m = form.normalised(8.0, 0.25, 1)
    np.testing.assert_allclose(m.amplitude, [0.25, 0.125, 0.5, 2.0, 1.0])
    np.testing.assert_allclose(m.phase_deg, [0.0, -170.0, 20.0, -160.0, 10.0], atol=1e-9)
    assert np.all((m.phase_deg > -180.0) & (m.phase_deg <= 180.0))
    with pytest.raises(ValueError, match="already"):
        n.normalised()


def test_wrapped_phase_difference():
    assert wrap_degrees(170.0 - (-170.0)) == pytest.approx(-20.0)
    assert wrap_degrees(-180.0) == 180.0 and wrap_degrees(180.0) == 180.0
    a = _form([1.0, 1.0, 1.0, 1.0, 1.0], [0.0, 170.0, 0.0, 0.0, 0.0])
    b = _form([1.0, 1.0, 1.0, 1.0, 1.0], [0.0, -170.0, 0.0, 0.0, 0.0])
    row = compare_forms(a, b)[1]
    assert row.phase_difference_deg == pytest.approx(20.0)  # not −340°


def test_ratio_table_on_a_synthetic_pair():
    a = _form([6.0, 2.0, 1.0, 1.0, 0.5], [10.0, 40.0, -90.0, 0.0, 120.0], label="steady")
    factors = np.array([1.0, 2.59, 0.5, 1.2, 1.0])
    # b: every phase shifted by 77° (another run's time origin), DOF 3 (y_w3) turned by a further 173°
    shift = np.array([0.0, 173.0, 0.0, 0.0, 0.0])
    b = _form(a.amplitude * factors, np.degrees(a.phase) + 77.0 + shift, label="unsteady", f=2.1)
    rows = compare_forms(a, b)
    assert [r.name for r in rows] == list(NAMES)
    np.testing.assert_allclose([r.ratio for r in rows], factors)
    assert rows[1].change_pct == pytest.approx(159.0)
    np.testing.assert_allclose([r.phase_difference_deg for r in rows], shift, atol=1e-9)
    assert rows.extreme("change_pct").name == "y_w3"
    assert rows.extreme("phase_difference_deg").phase_difference_deg == pytest.approx(173.0)
    # normalised (each by its own largest: y_w1 and psi_w1 in both; phases relative to y_w1)
    np.testing.assert_allclose([r.normalised_b for r in rows], [1.0, 2.59 * 2 / 6, 0.5 / 6, 1.0, 0.5 / 1.2])
    np.testing.assert_allclose([r.normalised_phase_difference_deg for r in rows], shift, atol=1e-9)
    assert rows.mac_rotation < 1.0 and rows.frequency_b == 2.1
    text = format_comparison(rows)
    assert "+159.0%" in text and "+173.0" in text and "steady" in text and len(text.splitlines()) == 3 + 5 + 1


def test_modal_assurance():
    a = _form([4.0, 2.0, 1.0, 1.0, 0.5], [10.0, 40.0, -90.0, 0.0, 120.0])
    same = _form(3.0 * a.amplitude, np.degrees(a.phase) - 65.0)  # any scale and common phase shift
    assert modal_assurance(a, same, "translation") == pytest.approx(1.0)
    assert modal_assurance(a, same, "rotation") == pytest.approx(1.0)
    e1 = _form([1.0, 0.0, 0.0, 1.0, 0.0], [0.0] * 5)
    e2 = _form([0.0, 1.0, 0.0, 0.0, 1.0], [0.0] * 5)
    assert modal_assurance(e1, e2, "translation") == pytest.approx(0.0)
    quad = _form([1.0, 1.0, 0.0, 1.0, 1.0], [0.0, 90.0, 0.0, 0.0, 90.0])
    assert modal_assurance(e1, quad, "rotation") == pytest.approx(0.5)


# -- the vehicle at 550 km/h -------------------------------------------------------------------

WINDOW = 15.0  # [s] analysed, the final part of 20 s runs (the hunting amplitudes settle within 2 s)


@pytest.fixture(scope="module")
def runs():
    import railsim
    from railsim.stability.equilibrium import initial_state

    out = {}
    for aero in ("steady", "unsteady"):
        model = railsim.load_vehicle(aero=aero, V=550 / 3.6)
        x0 = initial_state(model, disturbance=3e-3)
        out[aero] = railsim.simulate(model, t_end=20.0, dt=1e-4, x0=x0, output_dt=1e-3)
        assert out[aero].ok
    out["f_a"] = model.params["f_a"]
    return out


@pytest.fixture(scope="module")
def forms(runs):
    return steady_unsteady_forms(runs["steady"], runs["unsteady"], f_a=runs["f_a"], window=WINDOW)


@pytest.mark.slow
def test_self_excited_frequency_is_the_steady_hunting_frequency(forms):
    # the paper: f_s ≈ 2.33 Hz, f_u ≈ 2.29 Hz (1.75 % apart); this model (S1002/60E1) hunts at about 20.8 Hz
    assert forms.f_s == pytest.approx(20.8, abs=0.3)
    assert abs(forms.f_u - forms.f_s) < 0.1
    assert forms.f_a == 1.0
    assert forms.peaks[0].label == "f_u"


def test_form_at_f_u_is_the_steady_hunting_form(forms):
    cmp = forms.self_vs_steady
    # measured 0.9995 and 0.9994 (15 s window; a 10 s window gives 0.9998, a 5 s one only 0.80: see below)
    assert cmp.mac_translation > 0.99
    assert cmp.mac_rotation > 0.99
    # the hunting front bogie: DOFs 1, 2, 5, 8, 9, 12, 14 within 3 % and 2° (measured 1.6 % and 0.5°)
    front = [r for r in cmp if r.number in (1, 2, 5, 8, 9, 12, 14)]
    assert max(abs(r.change_pct) for r in front) < 3.0
    assert max(abs(r.phase_difference_deg) for r in front) < 2.0


def test_form_at_f_a_is_clearly_different(forms):
    cmp = forms.forced_vs_self
    # measured 0.017 (translations) and 0.002 (rotations): the forced response sways the car body
    assert cmp.mac_translation < 0.1
    assert cmp.mac_rotation < 0.1
    assert modal_assurance(forms.steady, forms.forced, "translation") < 0.1
    assert forms.forced.normalised().normalisation["translation"][0] == "y_c"
    assert forms.self_excited.normalised().normalisation["translation"][0] == "y_w2"


def test_the_rear_bogie_hunts_at_its_own_frequency(runs, forms):
    # In this model the two bogies are not locked: the rear one hunts at ≈ 20.59 Hz, 0.21 Hz below the front
    # one, under steady loads as well. So the rear-bogie entries of the forms at f_s and f_u are small
    # (< 10 % of the front's) and, 3 FFT bins from a larger peak, sensitive to the window (see the MAC note).
    sel = runs["steady"].window(WINDOW)
    f_rear, a_rear, _ = peak_frequency(runs["steady"].t[sel], runs["steady"].dof("y_w3")[sel], 20.6, width=0.3)
    assert 0.1 < forms.f_s - f_rear < 0.4
    assert a_rear > 0.5e-3
    s = forms.steady
    assert max(s.amplitude_of(n) for n in ("y_w3", "y_w4", "y_f2")) < 0.1 * s.amplitude_of("y_w1")


def test_vibration_form_keys_are_the_paper_numbering(runs):
    dofs = vehicle_dofs(runs["steady"])  # from the state roles of the model that computed the run
    assert len(dofs) == 17
    assert dofs[4] == "y_f1" and dofs[6] == "y_c" and dofs[7] == "psi_w1"
    assert dofs[11:] == ("phi_f1", "phi_f2", "psi_f1", "psi_f2", "phi_c", "psi_c")


@pytest.mark.slow
def test_plots_write_pngs(runs, forms, tmp_path):
    from railsim.plots.figures import plot_body_sections, plot_normalised_forms, plot_vibration_forms

    fs = forms.forms
    paths = [
        plot_vibration_forms({k: fs[k] for k in ("steady f_s", "unsteady f_u")}, tmp_path / "fig17.png"),
        plot_vibration_forms({k: fs[k] for k in ("unsteady f_u", "unsteady f_a")}, tmp_path / "fig19.png", zoom=10),
        plot_normalised_forms(fs, tmp_path / "fig18.png"),
        plot_body_sections(runs["unsteady"], 1.0 / runs["f_a"], tmp_path / "sections.png", t_start=2.0),
    ]
    for p in paths:
        data = p.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
