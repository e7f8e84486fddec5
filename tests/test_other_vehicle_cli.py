"""The commands on a vehicle other than the paper's: the single wheelset of ``single_wheelset.toml``.

Nothing in ``railsim simulate`` may assume the paper vehicle's state names
(y_w1, the four wheelsets, the car body): the wheelset whose section and
spectrum are reported comes from the model's state roles, and the running
safety criteria, which need a car body on two bogies, are skipped with a note.
"""

from __future__ import annotations

import json

import pytest
from cli_helpers import run_main
from conftest import SPECS

WHEELSET = str(SPECS / "single_wheelset.toml")


def _simulate(capsys, speed_kmh: float, *extra: str, t_end: float = 3.0, window: float = 1.0) -> dict:
    argv = ["simulate", "--spec", WHEELSET, "--aero", "none", "--speed", f"{speed_kmh:g}"]
    rc, out, err = run_main(capsys, *argv, "--t-end", f"{t_end:g}", "--window", f"{window:g}", "--json", *extra)
    assert rc == 0, err
    return json.loads(out)


@pytest.mark.slow
def test_the_single_wheelset_hunts_at_its_linear_frequency(capsys, tmp_path):
    """Linear analysis of the same spec: critical speed 569.3 km/h at 12.06 Hz.  Above it the 3 mm
    disturbance grows into flange-limited hunting (measured 3.59 mm at 12.33 Hz, 2 % above the
    linear frequency as the amplitude reaches the flange); at 200 km/h it dies out (0.000 mm)."""
    rc, out, err = run_main(capsys, "stability", "--spec", WHEELSET, "--aero", "none", "--json")
    assert rc == 0, err
    linear = json.loads(out)
    assert linear["linear_critical_speed_kmh"] == pytest.approx(569.3, abs=1.0)
    hunting = _simulate(capsys, 600, "--plot", str(tmp_path / "plots"))
    assert list(hunting["amplitudes_mm"]) == ["y_w"]
    assert 2.0 < hunting["amplitudes_mm"]["y_w"] < 7.0  # past the flange clearance, below the flange limit
    assert hunting["dominant_frequency_hz"] == pytest.approx(linear["frequency_hz"], rel=0.05)
    assert hunting["poincare_points"] >= 30  # one crossing per period of 3 s at 12 Hz, less the onset
    assert hunting["safety"] is None
    names = sorted(p.rsplit("/", 1)[-1] for p in hunting["plots"])
    assert names == ["poincare.png", "spectrum_y_w.png", "time_histories.png"]
    quiet = _simulate(capsys, 200)
    assert quiet["amplitudes_mm"]["y_w"] < 1e-3


def test_the_human_output_names_the_wheelset_and_skips_the_safety_criteria(capsys):
    argv = ["simulate", "--spec", WHEELSET, "--aero", "none", "--speed", "600", "--t-end", "1", "--quiet"]
    rc, out, err = run_main(capsys, *argv)
    assert rc == 0, err
    assert "dominant frequency of y_w:" in out
    assert "running safety: not assessed (the static wheel load needs the parameters" in out


@pytest.mark.slow
def test_the_single_wheelset_hunts_below_its_linear_critical_speed(capsys):
    """Its S1002/60E1 contact (conicity 0.37 at 1 mm, the two-point contact of new profiles) gives a
    subcritical wheelset cycle: path following from the cycle found at 550 km/h folds at 230.3 km/h
    (0.33 mm, 15.2 Hz), far below the linear 569.3 km/h.  Plain simulations bracket it: from 3 mm the
    motion dies out at 220 km/h and settles on a 0.44 mm, 14.7 Hz cycle at 240 km/h."""
    rc, out, err = run_main(capsys, "critical-speed", "--spec", WHEELSET, "--json", "--quiet")
    assert rc == 0, err
    d = json.loads(out)
    assert d["aero"] == "none"  # the spec has no aerodynamic loads: the default follows
    assert d["linear_critical_speed_kmh"] == pytest.approx(569.3, abs=1.0)
    assert d["nonlinear_critical_speed_kmh"] == pytest.approx(230.3, abs=1.0)
    assert list(d["amplitudes_mm"]) == ["y_w"]
    below = _simulate(capsys, 220, t_end=20.0, window=2.0)
    above = _simulate(capsys, 240, t_end=20.0, window=2.0)
    assert below["amplitudes_mm"]["y_w"] < 1e-6
    assert 0.2 < above["amplitudes_mm"]["y_w"] < 1.0
    assert above["dominant_frequency_hz"] == pytest.approx(d["frequency_hz"], rel=0.1)


def test_commands_default_to_no_aerodynamic_loads_and_refuse_others(capsys):
    rc, out, err = run_main(capsys, "info", "--spec", WHEELSET, "--json")
    assert rc == 0, err
    info = json.loads(out)
    assert info["aero"] == "none" and info["n_states"] == 6
    rc, out, err = run_main(capsys, "info", "--spec", WHEELSET, "--aero", "steady")
    assert rc != 0
    assert "--aero steady: the vehicle 'single_wheelset' has no aerodynamic loads" in err
    assert len(err.strip().splitlines()) == 1
