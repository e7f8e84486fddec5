"""Result files keep the track a run was on (DESIGN §4: "the track used, variables named by channel"), so that
the output channels of a loaded run on irregular track can be computed again from a fresh vehicle.

The run: the paper's vehicle under steady loads at 300 km/h, 1 s (83 m) on a synthetic German low-disturbance
track (seed 1), RK4 at 1e-4 s with a row every 1 ms.
"""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from cli_helpers import run_main

import railsim
from railsim.errors import InputError, ResultFileError
from railsim.model.track_input import TABLE_CHANNELS as TRACK_CHANNELS
from railsim.model.track_input import TrackTable
from railsim.running.result import CHECKSUM_ATTR, TRACK_COORD, TRACK_TABLE_VAR, SimulationResult, checksum
from railsim.running.simulate import simulate
from railsim.stability.equilibrium import initial_state
from railsim.track import synthetic_track

SPEED = 300 / 3.6
T_END = 1.0


def assert_close(y: np.ndarray, expected: np.ndarray, rel: float = 1e-9) -> None:
    """Every channel (column) within ``rel`` of its largest magnitude; NaN where the expected value is NaN."""
    assert y.shape == expected.shape
    np.testing.assert_array_equal(np.isnan(y), np.isnan(expected))
    scale = np.nanmax(np.abs(expected), axis=0)
    worst = np.nanmax(np.abs(y - expected) / np.where(scale > 0, scale, 1.0), axis=0)
    assert worst.max() <= rel, (worst.max(), int(worst.argmax()))


@pytest.fixture(scope="module")
def ideal():
    return railsim.load_vehicle(aero="steady").with_params(V=SPEED)


@pytest.fixture(scope="module")
def rough(ideal):
    """The vehicle on 200 m of german-low track (the rearmost wheelset starts at the record's start)."""
    return ideal.with_track(synthetic_track("german-low", 200.0, seed=1))


@pytest.fixture(scope="module")
def run(ideal, rough):
    """1 s on the rough track from the equilibrium plus 3 mm, its output channels computed from its own model."""
    r = simulate(rough, t_end=T_END, x0=initial_state(ideal), output_dt=1e-3)
    assert r.ok, r.message
    r.compute_outputs()
    return r


@pytest.fixture(scope="module")
def saved(run, tmp_path_factory):
    """The run saved as NetCDF-3 (float64), as compressed NetCDF-4 in float32, and with its outputs."""
    d = tmp_path_factory.mktemp("track_results")
    return {
        "plain": run.save(d / "plain.nc"),
        "small": run.save(d / "small.nc", precision="float32", compress=True),
        "outputs": run.save(d / "outputs.nc", outputs=True),
    }


def test_a_run_on_irregular_track_holds_its_table(run, rough):
    assert run.track is rough.track and not run.track.is_ideal
    assert run.attrs["track"] == rough.track.description and "seed 1" in run.attrs["track"]


@pytest.mark.parametrize("kind", ["plain", "small", "outputs"])
def test_the_track_table_round_trips_exactly_and_the_checksum_verifies(run, saved, kind):
    back = SimulationResult.load(saved[kind])  # verifies the checksum (raises when it does not match)
    table = back.track
    assert table is not None
    assert (table.s0, table.ds, table.start, table.description) == (
        run.track.s0,
        run.track.ds,
        run.track.start,
        run.track.description,
    )
    for c in TRACK_CHANNELS:
        np.testing.assert_array_equal(table.channels[c], run.track.channels[c])  # float64 also in a float32 file
    with xr.open_dataset(saved[kind], engine="h5netcdf" if kind == "small" else "scipy") as ds:
        assert checksum(ds) == ds.attrs[CHECKSUM_ATTR]


def test_the_track_variables_say_what_they_are(run):
    ds = run.to_xarray()
    assert dict(ds.sizes) == {"time": run.t.size}  # no dimension but time: to_dataframe is one row per step
    assert len(ds.to_dataframe()) == run.t.size
    table = ds[TRACK_TABLE_VAR]
    assert table.dims == () and table.attrs["kind"] == "track table"
    assert (table.attrs["grid_start_m"], table.attrs["spacing_m"]) == (run.track.s0, run.track.ds)
    # the track under the car body's centre, start + V t, as time series named by channel
    s = run.track.start + run.params["V"] * run.t
    np.testing.assert_allclose(ds[TRACK_COORD].values, s, rtol=0, atol=1e-12)
    assert ds[TRACK_COORD].attrs["units"] == "m"
    grid = run.track.s0 + run.track.ds * np.arange(run.track.n_points)
    for name, unit, axis in (
        ("alignment", "m", "+ to the right"),
        ("level", "m", "+ downward"),
        ("cross_level", "rad", "+ when the right rail is lower"),
    ):
        v = ds[name]
        assert v.dims == ("time",) and v.attrs["units"] == unit and v.attrs["kind"] == "track"
        assert axis in v.attrs["long_name"] and "model axes" in v.attrs["long_name"]
        assert table.attrs[f"units_{name}"] == unit
        np.testing.assert_array_equal(table.attrs[f"table_{name}"], run.track.channels[name])
        np.testing.assert_allclose(v.values, np.interp(s, grid, run.track.channels[name]), rtol=0, atol=1e-15)


def test_the_track_is_neither_a_state_nor_an_output(run, saved, rough):
    back = SimulationResult.load(saved["outputs"])
    assert back.state_names == run.state_names and back.output_names == list(rough.output_names)
    assert not set(TRACK_CHANNELS) & {*back.state_names, *back.output_names}
    np.testing.assert_array_equal(back.y, run.y)


def test_a_changed_track_value_is_caught_by_the_checksum(saved, tmp_path):
    with xr.open_dataset(saved["plain"], engine="scipy") as ds:
        changed = ds.load()
    level = np.array(changed[TRACK_TABLE_VAR].attrs["table_level"])
    level[len(level) // 2] += 1e-4
    changed[TRACK_TABLE_VAR].attrs["table_level"] = level
    path = tmp_path / "changed.nc"
    changed.to_netcdf(path, engine="scipy")
    with pytest.raises(ResultFileError, match="does not match the checksum"):
        SimulationResult.load(path)


def test_a_track_table_without_a_channel_is_a_damaged_file(saved, tmp_path):
    with xr.open_dataset(saved["plain"], engine="scipy") as ds:
        damaged = ds.load()
    del damaged[TRACK_TABLE_VAR].attrs["table_level"]
    damaged.attrs[CHECKSUM_ATTR] = checksum(damaged)
    path = tmp_path / "damaged.nc"
    damaged.to_netcdf(path, engine="scipy")
    with pytest.raises(ResultFileError, match="a track table without level"):
        SimulationResult.load(path)


@pytest.mark.parametrize("kind", ["plain", "small"])
def test_outputs_of_a_loaded_run_on_irregular_track_equal_the_run_s(run, saved, kind):
    back = SimulationResult.load(saved[kind])
    fresh = railsim.load_vehicle(aero="steady")  # on the ideal track, at its default speed
    y = back.compute_outputs(fresh)
    assert fresh.track.is_ideal and fresh.params["V"] != SPEED  # the model given is unchanged
    if kind == "plain":
        assert_close(y, run.y)
    else:  # states stored in float32: the track inputs (exact) agree still, the rest to float32
        inputs = [run.output_names.index(f"{c}{i}") for c in ("y_t", "z_t", "phi_t") for i in (1, 2, 3, 4)]
        np.testing.assert_allclose(y[:, inputs], run.y[:, inputs], rtol=1e-9, atol=1e-15)
    # on the ideal track the track inputs are zero: the table is what makes the outputs the run's
    j = run.output_names.index("y_t1")
    assert np.abs(run.y[:, j]).max() > 1e-4
    assert not fresh.outputs_many(back.t, back.x)[:, j].any()


def test_the_stored_table_wins_over_a_model_on_another_track(run, saved, ideal):
    back = SimulationResult.load(saved["plain"])
    other = ideal.with_track(synthetic_track("german-low", 200.0, seed=2))
    assert_close(back.compute_outputs(other), run.y)


def test_a_file_without_the_table_says_how_to_get_the_outputs(saved):
    old = SimulationResult.load(saved["plain"])
    old.track = None  # as read from a file written before railsim stored the table
    with pytest.raises(InputError, match=r"does not hold the track table.*railsim simulate --outputs"):
        old.compute_outputs(railsim.load_vehicle(aero="steady"))


def test_a_run_on_ideal_track_stores_no_track(ideal, tmp_path):
    r = simulate(ideal, t_end=0.05, x0=initial_state(ideal), output_dt=1e-3)
    assert r.track is None and r.attrs["track"] == "ideal"
    ds = r.to_xarray()
    assert TRACK_COORD not in ds.variables and not set(TRACK_CHANNELS) & set(ds.variables)
    back = SimulationResult.load(r.save(tmp_path / "ideal.nc"))
    assert back.track is None
    # a model on a rough track evaluates an ideal-track run on the ideal track
    rough = ideal.with_track(synthetic_track("german-low", 200.0, seed=1))
    np.testing.assert_array_equal(back.compute_outputs(rough), r.compute_outputs())


def test_a_track_channel_name_taken_by_a_state_is_refused():
    table = TrackTable(0.0, 1.0, {"alignment": np.array([0.0, 1e-3]), "level": np.zeros(2), "cross_level": np.zeros(2)})
    r = SimulationResult(np.arange(3.0), np.zeros((3, 2)), ["level", "q"], "ok", "ok", track=table)
    with pytest.raises(InputError, match="named 'level', the name of a track channel"):
        r.to_xarray()


def test_simulate_on_a_synthetic_track_keeps_what_the_outputs_need(capsys, tmp_path):
    """The command-line case: a run on german-low saved without outputs, its outputs computed from the file."""
    out = tmp_path / "rough.nc"
    argv = ["simulate", "--speed", "300", "--t-end", "0.2", "--track", "german-low", "--out", str(out), "--quiet"]
    rc, _, err = run_main(capsys, *argv)
    assert rc == 0, err
    back = SimulationResult.load(out)
    assert back.track is not None and "german-low" in back.track.description
    y = back.compute_outputs(railsim.load_vehicle(aero="steady"))
    assert np.abs(y[:, back.output_names.index("z_t1")]).max() > 0.0


def test_a_file_with_the_table_over_track_distance_still_loads(run, tmp_path):
    # the layout before the table moved into the attributes of track_table: a dimension track_distance
    ds = run.to_xarray().drop_vars([TRACK_TABLE_VAR, TRACK_COORD, *TRACK_CHANNELS])
    grid = run.track.s0 + run.track.ds * np.arange(run.track.n_points)
    ds = ds.assign_coords(
        {TRACK_COORD: (TRACK_COORD, grid, {"units": "m", "grid_start_m": run.track.s0, "spacing_m": run.track.ds})}
    )
    for c in TRACK_CHANNELS:
        ds[c] = ((TRACK_COORD,), run.track.channels[c], {"kind": "track"})
    ds.attrs[CHECKSUM_ATTR] = checksum(ds)
    ds.to_netcdf(tmp_path / "before.nc", engine="scipy")
    back = SimulationResult.load(tmp_path / "before.nc")
    for c in TRACK_CHANNELS:
        np.testing.assert_array_equal(back.track.channels[c], run.track.channels[c])
    assert (back.track.s0, back.track.ds) == (run.track.s0, run.track.ds)
