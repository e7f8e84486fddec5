"""The notebook-style example examples/study_and_run.py runs as a script and writes its figures."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import xarray as xr

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "study_and_run.py"
PNG = b"\x89PNG\r\n\x1a\n"


def test_the_example_runs_and_writes_its_figures(tmp_path):
    out = tmp_path / "figures"
    done = subprocess.run(
        [sys.executable, str(EXAMPLE), str(out)], capture_output=True, text=True, timeout=300, check=False
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert f"figures in {out.resolve()}" in done.stdout
    for name in ("run_time_histories.png", "study_level_means.png", "study/box_plots.png", "study/level_means.png"):
        data = (out / name).read_bytes()
        assert data.startswith(PNG) and len(data) > 10_000, name  # a drawn figure, not an empty canvas
    with xr.open_dataset(out / "study" / "results.nc") as results:
        assert results.sizes["case"] == 4 and int(results.attrs["n_ok"]) == 4
        assert results.attrs["response_name"] == "Y_over_Q_L1" and int(results.attrs["maximize"]) == 0
    assert "K_py [MN/m]" in (out / "study" / "report.txt").read_text()
