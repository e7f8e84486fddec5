"""Honest linearisation (issue 12, item 6), and SI search ranges that extend themselves (item 4).

Under the steady crosswind the 321.5 km/h linear critical speed comes from
linearising wheelset 4 at y = 0.200 mm, one table interval from the
two-point-contact jump at 0.205 mm.  ``railsim stability`` must say so and give
the linearisation on the table smoothed over ±0.5 mm beside the raw one.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_helpers import run_main

import railsim
import railsim.stability.linear
from railsim.contact.tables import ContactTable, conical_table
from railsim.stability.equilibrium import EquilibriumError
from railsim.stability.linear import NoCrossingError, linear_critical_speed
from railsim.stability.linearisation import (
    SMOOTHING_HALF_WIDTH,
    jump_warnings,
    smoothed_linear_critical_speed,
    smoothed_table,
    table_jumps,
)


@pytest.fixture(scope="module")
def steady():
    return railsim.load_vehicle(aero="steady")


def test_the_default_tables_jumps(steady):
    jumps = table_jumps(steady.contact_table)
    positions = sorted(round(1e3 * j.y, 3) for j in jumps)
    assert positions == [-6.275, -4.855, -0.205, 0.205, 4.855, 6.275]
    tread = next(j for j in jumps if abs(j.y - 0.205e-3) < 1e-6)
    assert tread.delta_r_step == pytest.approx(0.454e-3, abs=0.005e-3)  # two-point contact: Δr steps by 0.45 mm
    assert tread.angle_step == pytest.approx(0.0375, abs=0.001)
    assert tread.hi - tread.lo == pytest.approx(steady.contact_table.dy)  # one table interval


def test_smooth_geometry_has_no_jump_even_on_a_coarse_grid():
    assert table_jumps(conical_table(0.2, n=41)) == []  # Δr steps by 0.4 mm per interval, evenly
    assert table_jumps(conical_table(0.05)) == []


def test_moving_average_turns_a_jump_into_a_ramp_of_the_documented_width():
    base = conical_table(0.05, y_max=0.01, n=2001)  # dy = 10 um
    ch = {k: v.copy() for k, v in base.channels.items()}
    ch["r_R"] = ch["r_R"] + np.where(base.y > 0.0, 1e-3, 0.0)  # r_R steps by 1 mm at y = 0
    t = ContactTable(base.y, ch, "step", base.normal_load)
    s = smoothed_table(t)
    k = np.abs(t.y) < 2e-3
    slope = np.gradient(s.channels["r_R"] - base.channels["r_R"], t.y)
    # the 1 mm step becomes a ramp 2 x 0.5 mm wide: slope 1 (m per m) inside it, 0 outside
    assert np.max(slope[k]) == pytest.approx(1e-3 / (2 * SMOOTHING_HALF_WIDTH), rel=0.02)
    inside = np.abs(t.y) < SMOOTHING_HALF_WIDTH - 2e-5
    outside = (np.abs(t.y) > SMOOTHING_HALF_WIDTH + 2e-5) & k
    assert np.all(slope[inside] > 0.95) and np.all(np.abs(slope[outside]) < 1e-9)
    # a linear channel (away from the ends) is unchanged, so a cone keeps its conicity
    mid = np.abs(t.y) < 8e-3
    np.testing.assert_allclose(s.channels["r_L"][mid], t.channels["r_L"][mid], atol=1e-15)
    assert s.description == "step, smoothed ±0.5 mm" and s.dy == t.dy
    assert table_jumps(t) and not table_jumps(s)


def test_jump_warning_within_one_interval_only(steady):
    table = steady.contact_table
    x = np.zeros(steady.n_states)
    i4 = steady.state_index("y_w4")
    x[i4] = 0.2001e-3
    (w,) = jump_warnings(table, steady, x)
    assert (w.wheelset, w.state) == (4, "y_w4") and w.jump.y == pytest.approx(0.205e-3, abs=1e-9)
    d = w.as_dict()
    assert d["y_mm"] == pytest.approx(0.2001) and d["jump_mm"] == pytest.approx(0.205, abs=1e-6)
    x[i4] = 0.185e-3  # two intervals below the jump
    assert jump_warnings(table, steady, x) == []
    x[steady.state_index("y_w1")] = -0.215e-3  # one interval beyond the jump on the other side
    assert [w.wheelset for w in jump_warnings(table, steady, x)] == [1]


def test_smoothed_linearisation_leaves_the_vehicle_and_keeps_its_load(steady):
    raw = steady.contact_table
    loaded = steady.with_params(N_0=raw.normal_load * 1.01)  # an override survives the swap of table
    crit = smoothed_linear_critical_speed(loaded, v_min=300 / 3.6, v_max=600 / 3.6, n=13)
    assert loaded.contact_table is raw and loaded.params["N_0"] == pytest.approx(raw.normal_load * 1.01)
    assert steady.params["N_0"] == raw.normal_load
    assert 3.6 * crit.speed > 380  # off the jump: far above the raw 321.5 km/h


@pytest.mark.slow
def test_stability_command_warns_and_offers_the_smoothed_linearisation(capsys, steady):
    rc, out, err = run_main(capsys, "stability", "--aero", "steady", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["linear_critical_speed_kmh"] == pytest.approx(321.5, abs=0.5)
    (w,) = d["warnings"]
    assert w["wheelset"] == 4 and abs(w["y_mm"] - w["jump_mm"]) <= w["table_interval_mm"]
    assert w["jump_mm"] == pytest.approx(0.205, abs=0.001) and w["y_mm"] == pytest.approx(0.200, abs=0.002)
    assert d["smoothing_half_width_mm"] == 0.5
    assert d["linear_critical_speed_smoothed_kmh"] == pytest.approx(411.5, abs=2.0)
    assert d["smoothed"]["equilibrium_mm"]["y_w4"] < 0.15  # smoothed, wheelset 4 is off the jump
    assert "y_w4" in next(row for row in d["sweep"] if row["speed_kmh"] == 400.0)["near_jump"]
    rc, text, err = run_main(capsys, "stability", "--aero", "steady")
    lines = text.splitlines()
    assert lines[1].startswith("warning: wheelset 4 is linearised at y = 0.200 mm")
    assert "smoothed over ±0.5 mm" in lines[2] and "411." in lines[2]


def test_a_sweep_that_loses_its_equilibrium_stops_with_a_note_in_km_h(capsys, monkeypatch):
    """Whether and where the equilibrium is lost at extreme speeds depends on the solver's release
    (SciPy 1.17 finds one at 1500 km/h where an earlier one did not), so the loss is made here: every
    equilibrium from 500 km/h on fails.  The note says where in km/h (not V in m/s), in the JSON and
    in the human output."""
    at = railsim.stability.linear._Linearisation.at

    def failing_at(self, value):
        if value >= 500 / 3.6 - 1e-9:
            raise EquilibriumError("equilibrium: no method converged (made to fail by the test)")
        return at(self, value)

    monkeypatch.setattr(railsim.stability.linear._Linearisation, "at", failing_at)
    rc, out, err = run_main(capsys, "stability", "--aero", "none", "--speeds", "300:700:50", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert [row["speed_kmh"] for row in d["sweep"]] == [300.0, 350.0, 400.0, 450.0]
    (note,) = [n for n in d["notes"] if n.startswith("the sweep stopped at")]
    assert note.startswith("the sweep stopped at 500.0 km/h: equilibrium: no method converged"), note
    assert "V = 138" not in json.dumps(d["notes"])
    rc, text, err = run_main(capsys, "stability", "--aero", "none", "--speeds", "300:700:50")
    assert rc == 0, err
    assert any(ln.startswith("note: the sweep stopped at 500.0 km/h") for ln in text.splitlines()), text


def test_no_warning_for_the_centred_vehicle_and_the_search_extends_above_the_sweep(capsys):
    rc, out, err = run_main(capsys, "stability", "--aero", "none", "--speeds", "100:800:50", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["warnings"] == [] and d["linear_critical_speed_smoothed_kmh"] is None
    assert d["linear_critical_speed_kmh"] == pytest.approx(1143.5, abs=0.2)  # above the sweep's 800 km/h
    assert "the search above it found 1143.5 km/h" in d["notes"][0]


# -- SI speeds and self-extending searches ----------------------------------------------------------------


def test_linear_critical_speed_is_si_and_extends_beyond_its_first_range():
    model = railsim.load_vehicle(aero="none")
    crit = linear_critical_speed(model)  # first range 100-800 km/h: the crossing is above it
    assert 3.6 * crit.speed == pytest.approx(1143.5, abs=0.1)
    assert crit.speed == pytest.approx(317.64, abs=0.05)  # m/s out
    with pytest.raises(NoCrossingError) as err:
        linear_critical_speed(model, v_max=800 / 3.6, v_limit=800 / 3.6)
    assert err.value.hi == pytest.approx(800 / 3.6) and err.value.max_real < 0
    with pytest.raises(TypeError):
        linear_critical_speed(model, 300.0, 1500.0)  # km/h positionally: refused, not read as m/s


def test_stable_up_to_the_limit_is_said_not_an_edge_value():
    model = railsim.load_vehicle(aero="none", contact="flanged-cone:0.05")
    with pytest.raises(NoCrossingError) as err:
        linear_critical_speed(model)
    e = err.value
    assert e.limit == pytest.approx(2000 / 3.6) and e.hi == pytest.approx(2000 / 3.6) and e.lost_at is None
    assert "searched up to the limit" in str(e)
