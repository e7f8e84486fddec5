"""Messages for people: a spec's warnings as one line each in the tool's voice, misspelled names with the
nearest ones (issue 25's frictions)."""

from __future__ import annotations

from pathlib import Path

import pytest

from railsim.cli.main import main
from railsim.errors import unknown_parameter

SINGLE = Path(__file__).resolve().parents[1] / "modelgen" / "vehicles" / "single_wheelset.toml"


@pytest.fixture()
def spec_with_unused(tmp_path, build_cache) -> Path:
    text = SINGLE.read_text()
    text = text.replace(
        "[parameters]\n", '[parameters]\nK_unused = { value = 1.0, unit = "N/m", description = "nothing uses it" }\n', 1
    )
    path = tmp_path / "unused.toml"
    path.write_text(text.replace('name = "single_wheelset"', 'name = "unused_param"', 1))
    return path


def test_a_spec_warning_is_one_line_in_the_tools_voice(capsys, spec_with_unused):
    assert main(["info", "--spec", str(spec_with_unused), "--aero", "none"]) == 0
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    warned = [line for line in err if "K_unused" in line]
    assert len(warned) == 1, err
    assert warned[0].startswith("railsim info: warning: unused.toml: parameter 'K_unused' is not used")
    # no Python warning machinery: no file name and line number of the source, no category, no source line
    assert not [line for line in err if "SpecWarning" in line or ".py:" in line or line.startswith("  ")]
    # the first use compiles, and says so in one line; the second finds it cached and says nothing about it
    compiled = [line for line in err if "compiling model 'unused_param' for its first use" in line]
    assert len(compiled) == 1 and compiled[0].startswith("railsim info: note: ")
    assert main(["info", "--spec", str(spec_with_unused), "--aero", "none"]) == 0
    assert "compiling" not in capsys.readouterr().err


def test_a_misspelled_parameter_names_the_nearest(capsys):
    assert main(["info", "--param", "K_sx1x=3"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "unknown parameter 'K_sx1x' (did you mean K_sx1" in err
    assert unknown_parameter("zzzz", ["K_px", "K_py"]) == "unknown parameter 'zzzz' (see `railsim info`)"


def test_headings_say_no_aerodynamic_loads(capsys):
    from railsim.model.parameters import aero_phrase

    assert [aero_phrase(a) for a in ("none", "steady", "unsteady")] == [
        "no aerodynamic loads",
        "steady aerodynamic loads",
        "unsteady aerodynamic loads",
    ]
    assert main(["simulate", "--speed", "250", "--aero", "none", "--t-end", "0.2", "--quiet"]) == 0
    head = capsys.readouterr().out.splitlines()[0]
    assert head.startswith("250 km/h, no aerodynamic loads,") and "none aerodynamic" not in head


def test_simulate_help_shows_the_defaults(capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for shown in ("simulated time [s] (default: 10.0)", "RK4 step [s] (default: 0.0001)", "(default: rk4)"):
        assert shown in text
    assert "the last 5 s, at most half the run" in text and "(default: None)" not in text
    assert "safety (default: the whole run)" in text


def test_simulate_assesses_safety_over_the_whole_run(capsys):
    argv = ["simulate", "--speed", "300", "--aero", "none", "--t-end", "1", "--quiet"]
    assert main(argv) == 0
    assert "running safety over the whole run (2 m sliding mean):" in capsys.readouterr().out
    assert main([*argv, "--window", "0.5"]) == 0
    assert "running safety over the last 0.5 s" in capsys.readouterr().out


def test_progress_in_a_log_is_plain_lines(capsys):
    """stderr redirected (not a terminal): no carriage returns, one line per report."""
    import time

    from railsim.running import ensemble

    start = time.perf_counter()
    for done in (0.0, 0.5, 1.0):
        ensemble._progress(True, done, 1.0, 4, start)
    err = capsys.readouterr().err
    assert "\r" not in err
    lines = err.splitlines()
    assert lines[0].startswith("progress: ensemble of 4:") and "100.0%" in lines[-1]
    assert len(lines) == 2  # the first and the last; the middle one within 10 s of the first is left out
    argv = ["lyapunov", "--speed", "300", "--aero", "none", "--t-end", "0.05", "--t-transient", "0", "--k", "1"]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "\r" not in err and "lyapunov: t =" in err


def test_a_users_spec_is_named_before_the_run(capsys):
    spec = Path(__file__).resolve().parents[1] / "modelgen" / "vehicles" / "single_wheelset.toml"
    rc = main(["simulate", "--spec", str(spec), "--speed", "100", "--aero", "none", "--t-end", "0.05", "--json"])
    out, err = capsys.readouterr()
    assert rc == 0 and out.startswith("{")
    lines = [line for line in err.splitlines() if "vehicle 'single_wheelset'" in line]
    assert lines == [f"railsim simulate: vehicle 'single_wheelset' from {spec} (6 states), contact S1002/60E1 1:40"]
