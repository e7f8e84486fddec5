"""generated/ is in sync with modelgen/, generation is deterministic, and the CLIs work."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import REPO, SPECS

from modelgen.generated import DEFAULT_OUT, stale_files

BIN = Path(sys.executable).parent


def run(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(list(args), capture_output=True, text=True, cwd=REPO, env={**os.environ, **(env or {})})


@pytest.fixture(scope="module")
def fresh_builds(tmp_path_factory) -> list[Path]:
    """generated/ built twice from scratch, in two processes with different hash seeds (the two derivations
    of this module)."""
    outs = []
    for seed in ("1", "2"):
        out = tmp_path_factory.mktemp(f"gen{seed}")
        r = run(
            str(BIN / "modelgen"), "build", "--out", str(out), "--no-compile", "--force", env={"PYTHONHASHSEED": seed}
        )
        assert r.returncode == 0, r.stderr
        outs.append(out)
    return outs


@pytest.mark.slow
def test_build_is_deterministic_across_processes_and_matches_generated(fresh_builds):
    names = sorted(p.name for p in fresh_builds[0].iterdir())
    assert names == sorted(p.name for p in fresh_builds[1].iterdir()) == sorted(p.name for p in DEFAULT_OUT.iterdir())
    for name in names:
        a = (fresh_builds[0] / name).read_bytes()
        assert a == (fresh_builds[1] / name).read_bytes(), name
        assert a == (DEFAULT_OUT / name).read_bytes(), f"generated/{name} differs from a fresh build"


@pytest.mark.slow
def test_modelgen_check_cli_detects_a_stale_file(fresh_builds, tmp_path):
    out = tmp_path / "gen"
    shutil.copytree(fresh_builds[0], out)
    assert run(str(BIN / "modelgen"), "check", "--out", str(out)).returncode == 0
    md = out / "paper_vehicle.md"
    md.write_text(md.read_text() + "edited by hand\n")
    r = run(str(BIN / "modelgen"), "check", "--out", str(out))
    assert r.returncode == 1
    assert "paper_vehicle.md" in r.stderr
    assert stale_files(out_dir=out) == ["paper_vehicle.md"]  # found by the file hashes, without a derivation


@pytest.mark.slow
def test_modelgen_show_prints_the_frame_equations():
    r = run(str(BIN / "modelgen"), "show", "f1")
    assert r.returncode == 0, r.stderr
    assert "M_f * ddy_f1 = F_yfL1 + F_yfL2 + F_yfR1 + F_yfR2" in r.stdout
    assert "F_yzd1" in r.stdout
    bad = run(str(BIN / "modelgen"), "show", "f9")
    assert bad.returncode != 0 and "unknown body 'f9'" in bad.stderr


def test_modelgen_build_reports_a_bad_spec_in_one_line(tmp_path):
    spec = tmp_path / "bad.toml"
    spec.write_text((SPECS / "single_wheelset.toml").read_text().replace('axis = "y"', 'axis = "w"', 1))
    out = tmp_path / "out"
    r = run(str(BIN / "modelgen"), "build", str(spec), "--out", str(out))
    assert r.returncode == 3  # bad input
    assert r.stderr.strip().count("\n") == 0
    assert "bad.toml: element 'F_yL', field 'axis'" in r.stderr
    assert not out.exists() or not any(out.iterdir())  # nothing half-written


def test_railsim_info_json():
    r = run(str(BIN / "railsim"), "info", "--json", "--param", "V=100")
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert info["n_states"] == 62 and info["states"][0] == "y_w1" and info["states"][-1] == "y_sxR2"
    params = {p["name"]: p for p in info["parameters"]}
    assert params["V"]["value"] == 100.0 and params["V"]["unit"] == "m/s"
    assert params["K_px"]["source"] == "Table 5" and params["mu"]["source"].startswith("default")
    assert len(info["model_hash"]) == 64


@pytest.mark.parametrize("arg", ["--param=V", "--param=nosuch=1", "--param=V=abc"])
def test_railsim_bad_parameter_is_one_line(arg):
    r = run(str(BIN / "railsim"), "info", arg)
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and "error" in r.stderr
