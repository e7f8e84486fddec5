"""The nonlinear critical speed is a fact about the vehicle, not about the run (issue: ensemble path following).

The same vehicle must give the same critical speed, within 1 km/h, when
(a) the path's step is 25 or 50 km/h, (b) the start is perturbed by 1e-12
relative, (c) the round-off differs: every member's start at every speed
perturbed by a seeded 1e-12 relative (what another BLAS kernel does to the
equilibrium's Newton steps, and more).  S1002/60E1 under steady loads: the
1 mm, 21 Hz wheelset cycle of both bogies, quasi-periodic (the bogies
unlocked), folds near 351 km/h onto a 0.1 mm oscillation of wheelset 4
about its contact-point jump.
"""

from __future__ import annotations

import pytest

import railsim
from railsim.stability import critical
from railsim.stability.hunting import EnsembleSettings

pytestmark = pytest.mark.slow  # a full critical-speed, bifurcation or study run per module

CASES = {
    "step 25": (25.0, EnsembleSettings()),
    "step 50": (50.0, EnsembleSettings()),
    "start perturbed 1e-12": (25.0, EnsembleSettings(start_perturbation=1e-12)),
    "round-off stand-in, seed 1": (25.0, EnsembleSettings(jitter=1)),
    "round-off stand-in, seed 2": (50.0, EnsembleSettings(jitter=2)),
}


@pytest.fixture(scope="module")
def s1002_steady():
    model = railsim.load_vehicle(aero="steady")
    return {
        name: critical.nonlinear_critical_speed(
            model, step=step / 3.6, settings=settings, linear=False, characterise_attractor=False
        )
        for name, (step, settings) in CASES.items()
    }


def test_every_variant_gives_the_same_critical_speed_within_1_kmh(s1002_steady):
    speeds = {name: 3.6 * r.speed for name, r in s1002_steady.items()}
    assert max(speeds.values()) - min(speeds.values()) <= 1.0, speeds
    # the fold of the wheelset cycle, above the 349 km/h of the vehicle without crosswind
    assert 349.0 < speeds["step 25"] < 353.0


def test_the_spread_brackets_the_critical_speed_and_is_narrow(s1002_steady):
    for name, r in s1002_steady.items():
        lo, hi = r.spread
        assert lo <= r.speed + 1e-9 <= hi + 0.25 / 3.6, name
        assert 3.6 * (hi - lo) < 2.0, (name, 3.6 * lo, 3.6 * hi)
        assert r.ensemble.bracket[1] - r.ensemble.bracket[0] <= 0.25 / 3.6 + 1e-9


def test_the_ensemble_has_members_of_both_step_sizes_and_an_attractor(s1002_steady):
    r = s1002_steady["step 25"]
    groups = {m.group for m in r.ensemble.members}
    assert groups == {0, 1} and len(r.ensemble.members) >= 8
    assert r.attractor is not None and r.attractor.hunting
    assert r.attractor.frequency == pytest.approx(21.6, abs=0.3)  # the wheelset cycle near its fold
    assert r.attractor.size == pytest.approx(0.40e-3, rel=0.15)
    assert r.ensemble.critical_branch >= 0


def test_the_command_and_the_demo_give_the_figures_of_railsim_stability(capsys, tmp_path):
    """One answer everywhere: critical-speed prints the linear critical speed of `railsim stability` with its
    contact-jump warning and smoothed figure, and the demo prints the nonlinear critical speed of the command."""
    import json

    from railsim.cli.demo import critical_case
    from tests.cli_helpers import run_main

    rc, out, err = run_main(capsys, "stability", "--json")
    assert rc == 0, err
    stab = json.loads(out)
    rc, out, err = run_main(capsys, "critical-speed", "--quiet", "--json")
    assert rc == 0, err
    crit = json.loads(out)
    assert crit["aero"] == stab["aero"] == "steady"  # one default aerodynamic case
    assert crit["linear_critical_speed_kmh"] == pytest.approx(stab["linear_critical_speed_kmh"], abs=1e-9)
    assert crit["linear_critical_speed_smoothed_kmh"] == pytest.approx(
        stab["linear_critical_speed_smoothed_kmh"], abs=1e-9
    )
    assert [w["wheelset"] for w in crit["linear_warnings"]] == [w["wheelset"] for w in stab["warnings"]] == [4]
    demo = critical_case("S1002/60E1", tmp_path)  # the command's computation and its text lines
    assert demo["nonlinear_critical_speed_kmh"] == crit["nonlinear_critical_speed_kmh"]
    text = "\n".join(demo["lines"])
    assert "warning: wheelset 4 is linearised" in text and "smoothed over ±0.5 mm" in text
    assert any(line.startswith("nonlinear critical speed (path): 350.7 km/h") for line in demo["lines"])


def test_the_bifurcation_type_says_where_the_hunting_is_born():
    from types import SimpleNamespace as NS

    from railsim.stability.critical import bifurcation_type

    def report(speed, smoothed=None, warnings=()):
        return NS(critical=NS(speed=speed), smoothed=None if smoothed is None else NS(speed=smoothed),
                  warnings=list(warnings))

    tol = 0.25 / 3.6
    kind, note = bifurcation_type(300 / 3.6, report(400 / 3.6), tol)
    assert kind == "subcritical" and "100.0 km/h below" in note
    kind, note = bifurcation_type(400.1 / 3.6, report(400 / 3.6), tol)
    assert kind == "supercritical" and "born at the Hopf point" in note
    # the worn wheel of the issue: hunting followed down to 1234.9 km/h, above the linear 1203.5
    kind, note = bifurcation_type(1234.9 / 3.6, report(1203.5 / 3.6), tol)
    assert kind == "supercritical" and "31.4 km/h above" in note
    # on a contact jump the smoothed figure is the one compared with
    kind, note = bifurcation_type(350.7 / 3.6, report(321.5 / 3.6, 411.5 / 3.6, ["jump"]), tol)
    assert kind == "subcritical" and "smoothed table" in note
    assert bifurcation_type(None, report(400 / 3.6), tol) == (None, "")
    kind, _ = bifurcation_type(700 / 3.6, NS(critical=None, smoothed=None, warnings=[]), tol)
    assert kind == "subcritical"  # stable over the whole range, yet hunting
