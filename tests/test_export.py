"""Result files of the paper's vehicle as tables (issue 25): one row per time step, states and parameters with
units, the speed in the file, and ``railsim export RUN.nc --csv FILE`` (DESIGN §4).

The run: ``railsim simulate --speed 300 --aero steady --t-end 0.5 --outputs`` (501 rows, 62 states, the output
channels); the track columns on a hand-made straight ramp of alignment, where the answer is known.
"""

from __future__ import annotations

import csv
import io

import numpy as np
import pytest
import xarray as xr
from cli_helpers import run_main

import railsim
from railsim.errors import EXIT_INPUT, EXIT_USAGE
from railsim.model.track_input import TrackTable
from railsim.running.export import time_series, write_csv
from railsim.running.result import SimulationResult

SPEED_KMH = 300.0


@pytest.fixture(scope="module")
def model():
    return railsim.load_vehicle(aero="steady")


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    """The run as ``railsim simulate`` writes it."""
    out = tmp_path_factory.mktemp("export") / "run.nc"
    from railsim.cli.main import main

    argv = ["simulate", "--speed", "300", "--aero", "steady", "--t-end", "0.5", "--outputs", "--out", str(out)]
    assert main([*argv, "--quiet"]) == 0
    return out


@pytest.fixture(scope="module")
def dataset(run_file):
    with xr.open_dataset(run_file, engine="scipy") as ds:
        return ds.load()


def read_csv(text: str) -> tuple[list[str], np.ndarray]:
    rows = list(csv.reader(io.StringIO(text)))
    return rows[0], np.array([[float(v) for v in row] for row in rows[1:]])


def test_the_main_dataset_is_one_row_per_time_step(dataset):
    n = dataset.sizes["time"]
    assert n == 501 and dict(dataset.sizes) == {"time": n}  # no orphan dimension (it was time x 62 states)
    frame = dataset.to_dataframe()
    assert len(frame) == n
    np.testing.assert_array_equal(frame.index.to_numpy(), dataset["time"].values)
    scalars = [v for v in dataset.data_vars if dataset[v].dims == ()]
    assert all(dataset[v].attrs["kind"] == "parameter" for v in scalars)
    assert all(dataset[v].dims in {("time",), ()} for v in dataset.data_vars)


def test_states_carry_units_and_long_names(dataset, model):
    names = dataset.attrs["state_names"].split()
    assert names == list(model.state_names)
    for info in model.state_info:
        attrs = dataset[info["name"]].attrs
        assert attrs["units"] == info["unit"] and attrs["kind"] == "state" and attrs["long_name"], info["name"]
    assert dataset["y_w1"].attrs["long_name"] == "lateral displacement of wheelset 1"
    assert dataset["dpsi_c"].attrs["long_name"] == "yaw rate of car body"
    assert dataset["dpsi_c"].attrs["units"] == "rad/s"
    assert dataset["y_hxL1"].attrs["long_name"] == "internal displacement of element F_yhxL1"


def test_parameters_read_back_with_their_units_and_the_model_s_values(run_file, dataset, model):
    back = SimulationResult.load(run_file)
    expected = {**model.params, "V": SPEED_KMH / 3.6}
    assert back.params == expected  # exact: float64 values
    assert not [k for k in dataset.attrs if k.startswith("param_")]
    for name, value in expected.items():
        var = dataset[name]
        assert var.dims == () and float(var) == value and var.attrs["kind"] == "parameter", name
        assert var.attrs["units"] == model.parameter_info[name]["unit"], name
        assert back.param_info[name]["source"] == model.parameter_info[name]["source"], name
    assert dataset["K_px"].attrs["units"] == "N/m" and dataset["K_px"].attrs["long_name"].startswith("Longitudinal")


def test_the_file_says_speed_aerodynamics_contact_and_track(dataset):
    v = dataset["V"]
    assert float(v) == pytest.approx(83.3333333, rel=1e-9) and v.attrs["units"] == "m/s"
    assert v.attrs["speed_kmh"] == pytest.approx(SPEED_KMH, rel=1e-12)
    assert v.attrs["long_name"] == "vehicle speed, 300 km/h"  # not the spec default's 550 km/h
    assert (dataset.attrs["aero"], dataset.attrs["contact"], dataset.attrs["track"]) == (
        "steady",
        "S1002/60E1 1:40",
        "ideal",
    )
    assert dataset.attrs["title"].startswith("railsim run: 300 km/h (V = 83.3333 m/s), aero steady, contact S1002")


def test_the_csv_is_the_file_to_the_last_bit(capsys, tmp_path, run_file, dataset):
    out = tmp_path / "run.csv"
    rc, stdout, err = run_main(capsys, "export", str(run_file), "--csv", str(out))
    assert rc == 0, err
    header, values = read_csv(out.read_text())
    names = [h.split(" [")[0] for h in header]
    states = dataset.attrs["state_names"].split()
    outputs = [v for v in dataset.data_vars if dataset[v].attrs.get("kind") == "output"]
    columns = 1 + len(states) + len(outputs)
    assert stdout.startswith(
        f"{out}: 501 rows (one per time step) x {columns} columns: time, 62 states, {len(outputs)} outputs"
    )
    assert names == ["time", *states, *outputs] and values.shape == (dataset.sizes["time"], len(names))
    assert header[:2] == ["time [s]", "y_w1 [m]"] and header[names.index("Q_L1")] == "Q_L1 [N]"
    for j, name in enumerate(names):
        np.testing.assert_array_equal(values[:, j], dataset[name].values, err_msg=name)  # NaN where NaN


def test_columns_to_stdout(capsys, run_file, dataset):
    rc, stdout, err = run_main(capsys, "export", str(run_file), "--csv", "-", "--columns", "Q_L1, y_w1")
    assert rc == 0 and err == "", err
    header, values = read_csv(stdout)
    assert header == ["time [s]", "Q_L1 [N]", "y_w1 [m]"] and len(values) == dataset.sizes["time"]
    np.testing.assert_array_equal(values[:, 1], dataset["Q_L1"].values)


@pytest.mark.parametrize(
    "argv, status, fragment",
    [
        (["missing.nc", "--csv", "x.csv"], EXIT_INPUT, "missing.nc: cannot read (No such file or directory)"),
        (["notes.nc", "--csv", "x.csv"], EXIT_INPUT, "notes.nc: not a NetCDF file"),
        (["RUN", "--csv", "x.csv", "--columns", "y_w9"], EXIT_INPUT, "RUN: no column 'y_w9' in this run (did you"),
        (["RUN", "--csv", "x.csv", "--columns", "V"], EXIT_INPUT, "no column 'V': V is a parameter of the run"),
        (["RUN", "--csv", "x.csv", "--columns", "y_w1,,Q_L1"], EXIT_USAGE, "an empty column name"),
        (["RUN", "--csv", "-", "--json"], EXIT_USAGE, "--json and --csv - both write to standard output"),
        (["RUN", "--csv", "x.txt"], EXIT_USAGE, "--csv x.txt: the file must end in .csv"),
    ],
)
def test_errors_are_one_line_naming_the_file_and_write_nothing(
    capsys, tmp_path, monkeypatch, run_file, argv, status, fragment
):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "notes.nc").write_text("my notes\n")
    (tmp_path / "x.csv").write_text("kept\n")
    argv = [str(run_file) if a == "RUN" else a for a in argv]
    fragment = fragment.replace("RUN", str(run_file))
    rc, stdout, err = run_main(capsys, "export", *argv)
    lines = err.strip().splitlines()
    assert rc == status and len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith("railsim export: error: ") and fragment in lines[0], lines[0]
    assert stdout == "" and (tmp_path / "x.csv").read_text() == "kept\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.nc", "x.csv"]


def test_the_track_columns_are_the_track_under_the_car_body():
    """A straight ramp of alignment, 0.1 mm per metre from s = 0: at speed V from ``start`` the car body's centre
    is at s = start + V t and the alignment under it is 1e-4 (start + V t), whatever the grid."""
    s = np.arange(0.0, 101.0, 0.5)
    table = TrackTable(
        0.0, 0.5, {"alignment": 1e-4 * s, "level": np.zeros(s.size), "cross_level": np.zeros(s.size)}, start=7.0
    )
    t = np.linspace(0.0, 3.0, 31)
    r = SimulationResult(
        t, np.zeros((t.size, 1)), ["q"], "ok", "ok", params={"V": 25.0}, state_units=["m"], track=table
    )
    cols = {c.name: c for c in time_series(r)}
    assert list(cols) == ["time", "q", "track_distance", "alignment", "level", "cross_level", "curvature", "cant"]
    np.testing.assert_allclose(cols["track_distance"].values, 7.0 + 25.0 * t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(cols["alignment"].values, 1e-4 * (7.0 + 25.0 * t), rtol=0, atol=1e-16)
    assert cols["alignment"].header == "alignment [m]" and cols["cross_level"].header == "cross_level [rad]"
    buffer = io.StringIO()
    assert write_csv(r, buffer, columns=["alignment"]) == t.size
    header, values = read_csv(buffer.getvalue())
    assert header == ["time [s]", "alignment [m]"]
    np.testing.assert_array_equal(values[:, 1], cols["alignment"].values)


def test_a_file_of_the_old_layout_exports(capsys, tmp_path, run_file, dataset):
    """A file as railsim wrote it before issue 25 (``state`` coordinate, ``param_`` attributes) exports the same."""

    old = dataset.copy()
    states = old.attrs.pop("state_names").split()
    params = [v for v in old.data_vars if old[v].attrs.get("kind") == "parameter"]
    for name in params:
        old.attrs[f"param_{name}"] = float(old[name])
    old = old.drop_vars(params).assign_coords(state=("state", states))
    for k in ("title", "railsim_checksum"):
        old.attrs.pop(k)
    path = tmp_path / "old.nc"
    old.to_netcdf(path, engine="scipy")
    with pytest.warns(UserWarning, match="no checksum"):
        rc, stdout, err = run_main(capsys, "export", str(path), "--csv", "-", "--columns", "y_w1,Q_L1")
    assert rc == 0, err
    header, values = read_csv(stdout)
    assert header == ["time [s]", "y_w1 [m]", "Q_L1 [N]"]
    np.testing.assert_array_equal(values[:, 1], dataset["y_w1"].values)
