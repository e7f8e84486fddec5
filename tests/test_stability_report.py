"""The stability report behind ``railsim stability`` (issue 13: the CLI keeps argument parsing and printing only).

:func:`railsim.stability.report.stability_report` takes the vehicle and the
speeds in m/s and returns the sweep, the linear critical speed, the range
searched, the contact-jump warnings, the smoothed linearisation and the notes;
``as_dict()`` is the JSON of ``railsim stability --json``, unchanged.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import railsim
from railsim.cli.main import main
from railsim.jsonout import dumps
from railsim.model.parameters import MAX_SPEED
from railsim.stability.report import StabilityReport, stability_report

#: The command's default sweep, 100:1500:25 km/h, in m/s.
DEFAULT_SPEEDS = np.arange(100.0, 1500.0 + 12.5, 25.0) / 3.6


@pytest.fixture(scope="module")
def centred():
    return railsim.load_vehicle(aero="none")


@pytest.fixture(scope="module")
def steady():
    return railsim.load_vehicle(aero="steady")


@pytest.fixture(scope="module")
def centred_report(centred) -> StabilityReport:
    return stability_report(centred, DEFAULT_SPEEDS)


@pytest.fixture(scope="module")
def steady_report(steady) -> StabilityReport:
    return stability_report(steady, DEFAULT_SPEEDS)


def test_centred_critical_speed_is_the_readmes(centred_report):
    r = centred_report
    # the README's 1143.5 km/h and 20.40 Hz; Brent brackets the crossing to 0.05 km/h
    assert 3.6 * r.critical.speed == pytest.approx(1143.5, abs=0.1)
    assert r.critical.frequency_hz == pytest.approx(20.40, abs=0.01) and "y_w1" in r.critical.mode
    # the crossing lies inside the sweep: the range searched is the sweep's, in m/s
    assert r.searched == (pytest.approx(100 / 3.6), pytest.approx(1500 / 3.6))
    assert r.notes == [] and r.warnings == [] and r.smoothed is None and r.smoothing_half_width is None
    # centred, every wheelset sits on the track centre line (to rounding, below 1e-12 mm)
    assert set(r.equilibrium) == {"y_w1", "y_w2", "y_w3", "y_w4"}
    assert max(abs(v) for v in r.equilibrium.values()) < 1e-15
    # the sweep crosses between 1100 and 1200 km/h: stable below, unstable above
    real = r.sweep.max_real()
    kmh = 3.6 * r.sweep.values
    assert real[kmh < 1143].max() < 0 < real[kmh > 1144].min()
    assert r.max_real == pytest.approx(real.max())


@pytest.mark.slow
def test_steady_crosswind_warns_on_wheelset_4_and_reports_the_smoothed_speed(steady_report):
    r = steady_report
    # the README's 321.5 km/h: wheelset 4 pushed onto the two-point-contact jump at 0.205 mm
    assert 3.6 * r.critical.speed == pytest.approx(321.5, abs=0.1)
    (w,) = r.warnings
    assert w.wheelset == 4 and w.state == "y_w4"
    assert w.jump.y == pytest.approx(0.205e-3, abs=1e-6)
    assert w.interval == pytest.approx(1e-5) and abs(w.y - w.jump.y) <= w.interval  # one table interval: 0.01 mm
    assert r.equilibrium["y_w4"] == pytest.approx(0.200e-3, abs=0.002e-3)
    assert "wheelset 4 is linearised at y = 0.200 mm" in w.message() and "jump at 0.205 mm" in w.message()
    # the smoothed linearisation is tried by default (±0.5 mm) and finds the README's 411.5 km/h
    assert r.smoothing_half_width == 0.5e-3
    assert 3.6 * r.smoothed.speed == pytest.approx(411.5, abs=0.1)
    assert r.smoothed_equilibrium["y_w4"] < 0.15e-3  # smoothed, wheelset 4 is off the jump
    # Whether the equilibrium is found at 1500 km/h depends on the solver's release (SciPy 1.17 finds it,
    # an earlier one did not; the note itself is tested in test_linearisation): either way the search ends
    # at the last point swept, and a stop is a note in km/h.
    assert r.searched[1] == pytest.approx(r.sweep.values[-1])
    if r.sweep.stopped_at is None:
        assert r.notes == [] and r.sweep.values[-1] == pytest.approx(1500 / 3.6)
    else:
        (note,) = r.notes
        assert note.startswith(f"the sweep stopped at {3.6 * r.sweep.stopped_at:.1f} km/h: equilibrium:")
    # the sweep rows name the wheelsets near a jump: none at 300 km/h, wheelset 4 at 400 km/h
    near = dict(zip(np.round(3.6 * r.sweep.values, 6), r.near_jump, strict=True))
    assert near[300.0] == [] and "y_w4" in near[400.0]
    # the jumps of new S1002 on 60E1 1:40
    assert sorted(round(1e3 * j.y, 3) for j in r.jumps) == [-6.275, -4.855, -0.205, 0.205, 4.855, 6.275]


def test_a_sweep_without_a_crossing_extends_itself(centred):
    r = stability_report(centred, np.arange(100.0, 800.0 + 1, 50.0) / 3.6)
    assert r.sweep.max_real().max() < 0  # no crossing in 100-800 km/h
    assert 3.6 * r.critical.speed == pytest.approx(1143.5, abs=0.1)
    assert r.notes == ["no crossing in the sweep; the search above it found 1143.5 km/h"]
    assert r.searched == (pytest.approx(100 / 3.6), r.critical.speed)  # searched up to the speed found


@pytest.mark.slow
def test_stable_up_to_the_contact_models_range_is_a_note_not_an_edge_value():
    model = railsim.load_vehicle(aero="none", contact="flanged-cone:0.05")
    r = stability_report(model, np.arange(100.0, 800.0 + 1, 100.0) / 3.6)
    assert r.critical is None and r.equilibrium is None and r.warnings == []
    assert r.searched == (pytest.approx(100 / 3.6), pytest.approx(MAX_SPEED))
    (note,) = r.notes
    assert note == (
        "no crossing in the sweep nor above it: stable from 800.0 to 2000.0 km/h,"
        " the highest speed searched (2000 km/h, the contact model's range)"
    )
    d = r.as_dict()
    assert d["linear_critical_speed_kmh"] is None and d["searched_kmh"] == [100.0, 2000.0]


def test_already_unstable_at_the_first_speed(steady):
    r = stability_report(steady, np.array([400.0, 450.0, 500.0]) / 3.6)
    assert r.sweep.max_real()[0] > 0 and r.critical is None
    assert r.notes == ["already unstable at 400 km/h, the lowest speed of the sweep"]
    assert r.searched == (pytest.approx(400 / 3.6), pytest.approx(500 / 3.6))  # not extended


def test_smoothing_on_request_and_its_failure_is_a_note(centred):
    r = stability_report(centred, np.arange(800.0, 1400.0 + 1, 100.0) / 3.6, smooth_half_width=0.3e-3)
    assert 3.6 * r.critical.speed == pytest.approx(1143.5, abs=0.1) and r.warnings == []
    assert r.smoothing_half_width == 0.3e-3 and r.as_dict()["smoothing_half_width_mm"] == pytest.approx(0.3)
    # averaged over ±0.3 mm the jumps at ±0.205 mm raise the centred conicity: unstable already at 800 km/h
    assert r.smoothed is None
    (note,) = r.notes
    assert note.startswith("on the table smoothed over ±0.3 mm: critical_value: already unstable")


def test_the_vehicle_is_unchanged(steady):
    table, speed = steady.contact_table, steady.params["V"]
    stability_report(steady, np.array([300.0, 350.0]) / 3.6)  # warns, so linearises on the smoothed table too
    assert steady.contact_table is table and steady.params["V"] == speed


@pytest.mark.parametrize(
    "speeds",
    [np.array([]), np.array([[100.0, 200.0]]), np.array([200.0, 100.0]), np.array([0.0, 100.0]), np.array([np.nan])],
)
def test_bad_speeds_are_refused(centred, speeds):
    with pytest.raises(ValueError, match="stability_report: speeds"):
        stability_report(centred, speeds)


@pytest.mark.parametrize("half", [0.0, -1e-3, float("nan")])
def test_bad_half_width_is_refused(centred, half):
    with pytest.raises(ValueError, match="smooth_half_width"):
        stability_report(centred, np.array([100.0, 200.0]) / 3.6, smooth_half_width=half)


@pytest.mark.slow
def test_as_dict_is_the_commands_json(capsys, steady_report):
    d = steady_report.as_dict()
    assert list(d) == [
        "aero",
        "contact",
        "linear_critical_speed_kmh",
        "mode",
        "frequency_hz",
        "mode_shape",
        "equilibrium_mm",
        "warnings",
        "contact_jumps_mm",
        "smoothing_half_width_mm",
        "linear_critical_speed_smoothed_kmh",
        "smoothed",
        "searched_kmh",
        "neutral_states",
        "notes",
        "note",
        "sweep",
        "plot",
    ]
    assert d["aero"] == "steady" and d["contact"] == "S1002/60E1 1:40" and d["plot"] is None
    assert d["linear_critical_speed_kmh"] == 3.6 * steady_report.critical.speed  # km/h where the key says so
    assert d["equilibrium_mm"]["y_w4"] == 1e3 * steady_report.equilibrium["y_w4"]
    assert d["searched_kmh"] == pytest.approx([100.0, 3.6 * steady_report.searched[1]])
    assert d["smoothing_half_width_mm"] == 0.5
    assert len(d["sweep"]) == len(steady_report.sweep.values) and d["sweep"][0]["speed_kmh"] == 100.0
    # the command prints exactly this object, to the last bit
    assert main(["stability", "--aero", "steady", "--json"]) == 0
    out, err = capsys.readouterr()
    assert out == dumps(d) + "\n", err
    assert json.loads(out)["linear_critical_speed_smoothed_kmh"] == 3.6 * steady_report.smoothed.speed
