"""The vehicle under unsteady aerodynamic loads: unsteady critical speed, its bracket, the commands.

Facts checked:
- just below the unsteady critical speed the response is forced-periodic (the
  stroboscopic samples at 1/f_a are one point, no self-excited component),
  just above it quasi-periodic (a self-excited component of the size of the
  hunting beside the forced vibration), each seen on a longer run from the
  state on the quasi-periodic motion than the search itself used;
- the bracket is 0.5 km/h wide, and the unsteady and steady critical speeds
  are both the end of the same hunting branch (within 10 % of each other);
- the commands' JSON contracts.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import railsim
from railsim.cli.main import main
from railsim.stability.unsteady import forcing_period, response_at

pytestmark = pytest.mark.slow  # a full critical-speed, bifurcation or study run per module


@pytest.fixture(scope="module")
def critical():
    """``railsim critical-speed --aero unsteady --json`` once for the module."""
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["critical-speed", "--aero", "unsteady", "--json", "--quiet"]) == 0
    return json.loads(buf.getvalue())


def test_unsteady_critical_speed_json(critical):
    out = critical
    for key in ("unsteady_critical_speed_kmh", "steady_critical_speed_kmh", "bracket_kmh", "state_above"):
        assert key in out
    lo, hi = out["bracket_kmh"]
    assert 0 < hi - lo <= 0.5
    assert lo < out["unsteady_critical_speed_kmh"] < hi
    assert len(out["state_above"]) == len(out["state_names"]) == 62
    assert out["below"]["verdict"] == "forced-periodic" and out["above"]["verdict"] == "quasi-periodic"
    s = out["steady_critical_speed_kmh"]
    assert s is not None and abs(out["unsteady_critical_speed_kmh"] - s) < 0.1 * s
    assert set(out["amplitudes_mm"]) == {"y_w1", "y_w2", "y_w3", "y_w4", "y_f1", "y_f2", "y_c"}  # Fig. 8's


def test_bracket_is_periodic_below_and_quasi_periodic_above(critical):
    """A longer look than the search's (30 s settling, 30 periods) from the state above the bracket."""
    model = railsim.load_vehicle(aero="unsteady")
    lo, hi = (v / 3.6 for v in critical["bracket_kmh"])
    x = np.array(critical["state_above"])
    above, _ = response_at(model.with_params(V=hi), x, settle=30.0, periods=30)
    below, rec = response_at(model.with_params(V=lo), x, settle=30.0, periods=30)
    assert above.quasi_periodic
    wheelsets = slice(0, 4)
    assert np.max(above.self_excited[wheelsets]) > 1e-5  # > 10 µm: hunting, not rounding
    assert not below.quasi_periodic
    assert below.ratio < 0.05
    # forced-periodic: the stroboscopic samples of the wheelsets are one point (spread below 1 µm)
    assert np.max(below.strobe_spread[wheelsets]) < 1e-6
    # and the remaining motion is the forced vibration at the loads' period
    assert forcing_period(model) == pytest.approx(1.0 / model.params["f_a"])
    assert np.max(below.total[wheelsets]) > 10 * np.max(below.self_excited[wheelsets])


def test_lyapunov_command_json(capsys):
    assert main(["lyapunov", "--speed", "550", "--t-end", "1.0", "--t-transient", "0.5", "--k", "2", "--json",
                 "--quiet"]) == 0  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    assert len(out["exponents"]) == 2 and out["exponents"][0] >= out["exponents"][1]
    hist = out["history"]
    assert len(hist["t_s"]) == len(hist["exponents"]) >= 2 and len(hist["exponents"][0]) == 2
    assert hist["exponents"][-1] == pytest.approx(out["exponents"])
    assert out["neutral"] == ["beta_w1", "beta_w2", "beta_w3", "beta_w4"]


def test_lyapunov_command_rejects_bad_input(capsys):
    assert main(["lyapunov", "--speed", "550", "--k", "many", "--quiet"]) == 2
    assert main(["lyapunov", "--speed", "550", "--t-end", "5", "--t-transient", "6", "--quiet"]) == 2
    assert main(["lyapunov", "--speed", "550", "--series", "y_w9", "--t-end", "1", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("railsim lyapunov: error:") for line in err)


def test_bifurcation_command_unsteady(tmp_path, capsys):
    plot = tmp_path / "fig24.png"
    assert main(["bifurcation", "--aero", "unsteady", "--speeds", "500:550:50", "--json", "--quiet",
                 "--plot", str(plot)]) == 0  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    assert [p["speed_kmh"] for p in out["points"]] == [550.0, 500.0]
    top = out["points"][0]
    assert top["verdict"] == "quasi-periodic" and top["self_excited_mm"]["y_w1"] > 0.1
    assert len(top["strobe_mm"]["y_w1"]) == 21
    # on the closed curve: the samples spread over about the self-excited amplitude
    spread = 0.5 * np.ptp(top["strobe_mm"]["y_w1"])
    assert 0.3 * top["self_excited_mm"]["y_w1"] < spread < 3 * top["self_excited_mm"]["y_w1"]
    assert plot.stat().st_size > 0 and (tmp_path / "fig24_strobe.png").stat().st_size > 0
