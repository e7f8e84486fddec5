"""The bifurcation diagram over the whole range, and the continuation it rests on.

Known answers:
- the subcritical Hopf normal form r' = mu r + r^3 - r^5, theta' = w: the
  unstable cycles r^2 = (1 - sqrt(1 + 4 mu)) / 2 are born at the Hopf point
  mu = 0 and meet the stable ones at the fold mu = -1/4 (r^2 = 1/2); with
  w = 0.2 the unstable cycles' multiplier reaches exp(2 pi / w * 1/4) = 2576;
- the single wheelset on springs (modelgen/vehicles/single_wheelset.toml):
  linear critical speed 569.3 km/h, a subcritical cycle that folds near
  230 km/h (both by simulation and by shooting).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import modelgen
from railsim.analysis import continue_periodic_orbits
from tests.cli_helpers import run_main

pytestmark = pytest.mark.slow  # a full critical-speed, bifurcation or study run per module

SINGLE = "modelgen/vehicles/single_wheelset.toml"


@pytest.fixture(scope="module")
def hopf(build_cache):
    r2 = "(x^2 + y^2)"
    return modelgen.build_ode(
        "ms_hopf", ["x", "y"], [f"mu*x - w*y + {r2}*x - {r2}^2*x", f"w*x + mu*y + {r2}*y - {r2}^2*y"],
        {"mu": -0.01, "w": 0.2},
    )


@pytest.mark.parametrize("segments", [1, 8])
def test_single_and_multiple_shooting_follow_the_unstable_branch_to_the_fold(hopf, segments):
    mu0 = -0.01
    r = np.sqrt((1 - np.sqrt(1 + 4 * mu0)) / 2)
    hopf = hopf.with_params(mu=mu0)
    b = continue_periodic_orbits(hopf, "mu", [r, 0.0], mu0, -0.3, period=2 * np.pi / 0.2, rtol=1e-10,
                                 segments=segments, max_points=150)
    assert b.folds.size == 1 and b.folds[0] == pytest.approx(-0.25, abs=1e-4)
    # every orbit on the branch: r^2 = (1 -+ sqrt(1 + 4 mu)) / 2, the unstable ones before the fold
    radius = b.amplitude[:, 0]
    expected = np.sqrt((1 - np.sqrt(1 + 4 * b.param)) / 2)
    expected_stable = np.sqrt((1 + np.sqrt(1 + 4 * b.param)) / 2)
    err = np.minimum(np.abs(radius - expected), np.abs(radius - expected_stable))
    assert np.max(err) < 1e-4
    assert not b.stable[0] and np.max(np.abs(b.multipliers[:, 0])) > 1000


def test_the_branch_from_the_hopf_point_reaches_the_fold(hopf):
    hopf = hopf.with_params(mu=0.0)
    b = continue_periodic_orbits(hopf, "mu", [1e-3, 0.0], 0.0, -0.3, period=2 * np.pi / 0.2,
                                 amplitude_direction=[1.0, 0.0], bounds=(-0.3, 0.05), max_points=200)
    assert abs(b.param[0]) < 1e-5  # the first orbit, 1e-3 from the equilibrium, lies at the Hopf point
    assert b.folds.size >= 1 and b.folds[0] == pytest.approx(-0.25, abs=1e-4)


def test_the_single_wheelset_diagram_has_its_fold_both_ways_and_the_hopf_branch(capsys):
    rc, out, err = run_main(capsys, "bifurcation", "--spec", SINGLE, "--speeds", "200:600:50", "--quiet", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["linear_critical_speed_kmh"] == pytest.approx(569.3, abs=0.5)
    assert d["bifurcation_type"] == "subcritical"
    assert len(d["branches"]) == 1
    b = d["branches"][0]
    fold_sim = b["path"]["nonlinear_critical_speed_kmh"]
    fold_shoot = b["shooting"]["nonlinear_critical_speed_kmh"]
    assert fold_sim == pytest.approx(230.3, abs=2.0)
    assert abs(fold_shoot / fold_sim - 1) < 0.005  # the 0.5 %
    assert b["unstable_orbits"] > 10  # the branch goes on through the fold
    hopf = b["hopf_orbits"]
    # the first orbit is small (0.2 mm) and unstable, just below the Hopf point: the Hopf point is subcritical
    assert hopf and 540.0 < hopf[0]["speed_kmh"] < 569.3 and not hopf[0]["stable"]
    assert hopf[0]["amplitudes_mm"]["y_w"] < 0.5
    assert min(o["speed_kmh"] for o in hopf) == pytest.approx(fold_shoot, abs=1.0)  # the Hopf branch ends at the fold


def test_an_empty_range_says_so_and_draws_a_figure_with_a_message(capsys, tmp_path):
    png = tmp_path / "empty.png"
    rc, out, err = run_main(capsys, "bifurcation", "--spec", SINGLE, "--speeds", "100:200:50", "--quiet", "--json",
                            "--plot", str(png))
    assert rc == 0, err
    d = json.loads(out)
    assert d["branches"] == [] and d["nonlinear_critical_speed_kmh"] is None
    assert any("no hunting anywhere in 100-200 km/h" in n for n in d["notes"])
    assert png.stat().st_size > 10_000
