"""Result files and what ``railsim simulate`` keeps (reliability issue): damaged files, checksums, partial runs,
empty arguments, directories left behind, full disks.

Each failure is one line, ``railsim simulate: error: <file>: <what is wrong and what to do>``, with the
exit status of its class (:mod:`railsim.errors`), and leaves nothing half-written behind.  Result files are
built by hand here (a few states, no model to compile) unless the command itself is under test.
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from cli_helpers import run_main
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from railsim.atomic import atomic_write
from railsim.errors import EXIT_INPUT, EXIT_INTERRUPTED, EXIT_NUMERICAL, EXIT_USAGE, InputError, ResultFileError
from railsim.running.result import CHECKSUM_ATTR, ResultFileWarning, SimulationResult, checksum

RAILSIM = str(Path(sys.executable).parent / "railsim")

#: A short run of the paper's vehicle that ends well (status ok).
SHORT_OK = ["simulate", "--speed", "100", "--t-end", "0.5", "--quiet"]
#: A run that stops at a wheelset past the flange (status flange) after about 0.3 s simulated.
FLANGE = [
    "simulate", "--speed", "1000", "--aero", "none", "--contact", "conical:0.4", "--disturbance-mm", "13",
    "--t-end", "1", "--quiet",
]  # fmt: skip


def files_under(d: Path) -> set[str]:
    return {str(p.relative_to(d)) for p in d.rglob("*")}


def one_line_error(rc: int, err: str, status: int, fragment: str) -> str:
    """Assert a failure of one line on stderr with ``status`` and ``fragment``; return the line."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == status, err
    assert "Traceback" not in err and len(lines) == 1, err
    assert lines[0].startswith("railsim simulate: error: ") and fragment in lines[0], lines[0]
    return lines[0]


def hand_result(status: str = "ok", n: int = 200) -> SimulationResult:
    """A result of three states and two output channels (one with NaNs), with parameters and events."""
    t = np.linspace(0.0, 1.0, n)
    x = np.column_stack([np.sin(7 * t), np.cos(7 * t), 1e-3 * t])
    y = np.column_stack([1e4 + t, np.where(t > 0.5, np.nan, t)])
    return SimulationResult(
        t=t,
        x=x,
        state_names=["q", "dq", "s"],
        status=status,
        message="ok" if status == "ok" else f"stopped ({status}) at t = 1 s",
        params={"V": 27.7, "m": 1.5},
        model_hash="3d12fc0b",
        event_t=np.array([0.25, 0.75]),
        event_x=x[[50, 150]],
        event_index=np.array([0, 1]),
        state_units=["m", "m/s", "m"],
        output_names=["Q", "YQ"],
        output_units=["N", "1"],
        output_descriptions=["wheel load", "Y/Q"],
        y=y,
        attrs={"contact": "S1002/60E1 1:40", "aero": "none"},
    )


FORMATS = {
    "netcdf3": {"outputs": True},
    "netcdf3-float32": {"outputs": True, "precision": "float32"},
    "netcdf4-compressed": {"outputs": True, "compress": True},
}


@pytest.fixture(scope="module")
def saved(tmp_path_factory) -> dict[str, tuple[SimulationResult, bytes]]:
    """Per format: the result loaded back from its file, and the file's bytes."""
    d = tmp_path_factory.mktemp("saved")
    out = {}
    for name, kw in FORMATS.items():
        path = hand_result().save(d / f"{name}.nc", **kw)
        out[name] = (SimulationResult.load(path), path.read_bytes())
    return out


def load_bytes(tmp_path: Path, data: bytes) -> SimulationResult:
    path = tmp_path / "case.nc"
    path.write_bytes(data)
    return SimulationResult.load(path)


def same_result(a: SimulationResult, b: SimulationResult) -> bool:
    return (
        np.array_equal(a.t, b.t)
        and np.array_equal(a.x, b.x)
        and np.array_equal(a.y, b.y, equal_nan=True)
        and np.array_equal(a.event_x, b.event_x)
        and (a.status, a.message, a.params, a.model_hash) == (b.status, b.message, b.params, b.model_hash)
        and a.attrs == b.attrs
    )


# -- 1. damaged files: one error class, naming the file ----------------------------------------------------------


@pytest.mark.parametrize("fmt", sorted(FORMATS))
def test_the_round_trip_keeps_everything_and_verifies(tmp_path, fmt):
    original = hand_result()
    path = original.save(tmp_path / "run.nc", **FORMATS[fmt])
    with warnings.catch_warnings():
        warnings.simplefilter("error", ResultFileWarning)  # a file with a checksum loads without a warning
        back = SimulationResult.load(path)
    rtol = 1e-7 if "float32" in fmt else 0.0
    np.testing.assert_allclose(back.x, original.x, rtol=rtol, atol=0)
    np.testing.assert_allclose(back.y, original.y, rtol=rtol, atol=0)  # NaNs where they were
    assert np.array_equal(back.t, original.t) and back.event_index.tolist() == [0, 1]
    assert back.params == original.params and back.status == "ok" and back.attrs == original.attrs
    assert CHECKSUM_ATTR not in back.attrs  # the checksum is the file's, not carried into the next save
    with xr.open_dataset(path, engine="h5netcdf" if "compress" in fmt else "scipy") as ds:
        stored = str(ds.attrs[CHECKSUM_ATTR])
    assert stored.startswith("sha256:") and len(stored) == len("sha256:") + 64


@pytest.mark.parametrize("fmt", sorted(FORMATS))
def test_truncated_files_are_result_file_errors_naming_the_file(tmp_path, saved, fmt):
    """Cut at every byte of the header and at 150 places after it: never IndexError, KeyError or reshape."""
    data = saved[fmt][1]
    cuts = sorted({*range(0, min(len(data), 400)), *np.linspace(400, len(data) - 1, 150).astype(int).tolist()})
    messages = set()
    for cut in cuts:
        with pytest.raises(ResultFileError) as info:
            load_bytes(tmp_path, data[:cut])
        assert str(info.value).startswith(f"{tmp_path / 'case.nc'}: "), info.value
        messages.add(str(info.value).split(": ")[1].split(" (")[0])
    assert messages <= {
        "an empty file",
        "not a NetCDF file",
        "truncated or corrupted, cannot be read as NetCDF",
        "the content does not match the checksum stored when the file was written",
        "a railsim result without the attribute model_hash",  # a header cut inside its last attribute
    }, messages


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(fmt=st.sampled_from(sorted(FORMATS)), where=st.floats(0.0, 1.0), junk=st.binary(min_size=8, max_size=8))
def test_overwritten_bytes_fail_or_change_nothing(tmp_path_factory, saved, fmt, where, junk):
    """8 random bytes anywhere: a ResultFileError, or (padding, unused space) the very same result."""
    original, data = saved[fmt]
    at = int(where * (len(data) - 8))
    damaged = data[:at] + junk + data[at + 8 :]
    try:
        back = load_bytes(tmp_path_factory.mktemp("overwrite"), damaged)
    except ResultFileError:
        return
    assert same_result(back, original), (fmt, at, junk)


def test_a_nan_written_over_a_value_is_caught_by_the_checksum(tmp_path):
    """The audit's case: 8 bytes over one value of an uncompressed file loaded as ``ok`` with one NaN."""
    r = hand_result()
    r.x[123, 0] = 0.123456789  # a value to find in the file (NetCDF-3 is big-endian)
    data = r.save(tmp_path / "run.nc").read_bytes()
    at = data.index(np.array([0.123456789], dtype=">f8").tobytes())
    damaged = data[:at] + np.array([np.nan], dtype=">f8").tobytes() + data[at + 8 :]
    with pytest.raises(ResultFileError, match="the file was changed or damaged after it was written"):
        load_bytes(tmp_path, damaged)


def test_files_that_are_not_results_are_result_file_errors(tmp_path):
    cases = {
        "missing.nc": None,
        "empty.nc": b"",
        "text.nc": b"status = ok\n" * 20,
        "foreign3.nc": xr.Dataset({"a": ("x", [1.0, 2.0])}, attrs={"title": "other"}),
        "foreign4.nc": xr.Dataset({"a": ("x", [1.0, 2.0])}),
    }
    expected = {
        "missing.nc": "cannot read (No such file or directory)",
        "empty.nc": "an empty file",
        "text.nc": "not a NetCDF file",
        "foreign3.nc": "not a railsim result (a NetCDF file without the attributes status, message, method",
        "foreign4.nc": "not a railsim result (a NetCDF file without the attributes status, message, method",
    }
    for name, content in cases.items():
        path = tmp_path / name
        if isinstance(content, bytes):
            path.write_bytes(content)
        elif content is not None:
            content.to_netcdf(path, engine="h5netcdf" if name == "foreign4.nc" else "scipy")
        with pytest.raises(ResultFileError) as info:
            SimulationResult.load(path)
        assert str(info.value).startswith(f"{path}: {expected[name]}"), info.value
    with pytest.raises(ResultFileError, match="not a regular file"):
        SimulationResult.load(tmp_path)  # a directory
    # a railsim result with one of its attributes gone (written without the checksum: that is tested below)
    ds = hand_result().to_xarray()
    del ds.attrs["status"]
    ds.to_netcdf(tmp_path / "no_status.nc", engine="scipy")
    with pytest.raises(ResultFileError, match="a railsim result without the attribute status: damaged"):
        SimulationResult.load(tmp_path / "no_status.nc")


def test_a_result_file_error_is_bad_input_of_one_line():
    from railsim.cli.common import exit_status
    from railsim.errors import InputError

    assert issubclass(ResultFileError, InputError) and exit_status(ResultFileError("x.nc: damaged")) == EXIT_INPUT


# -- 2. the checksum ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("engine", ["scipy", "h5netcdf"])
def test_a_file_changed_after_it_was_written_is_refused(tmp_path, engine):
    """Rewritten through xarray (a valid NetCDF file, the old checksum kept): one value or the status changed."""
    path = hand_result(status="flange").save(tmp_path / "run.nc", compress=engine == "h5netcdf")
    with xr.open_dataset(path, engine=engine) as ds:
        ds = ds.load()
    for change in ("value", "status", "unit"):
        edited = ds.copy(deep=True)
        if change == "value":
            edited["q"].values[10] += 1e-12
        elif change == "status":
            edited.attrs["status"] = "ok"  # a partial run passed off as complete
        else:
            edited["q"].attrs["units"] = "mm"
        target = tmp_path / f"{change}.nc"
        edited.to_netcdf(target, engine=engine)
        with pytest.raises(ResultFileError) as info:
            SimulationResult.load(target)
        assert str(info.value) == (
            f"{target}: the content does not match the checksum stored when the file was written: the file was "
            "changed or damaged after it was written; compute the run again"
        )
    ds.to_netcdf(tmp_path / "same.nc", engine=engine)  # rewritten unchanged: still verifies
    assert SimulationResult.load(tmp_path / "same.nc").status == "flange"


def test_a_file_without_a_checksum_loads_with_a_warning(tmp_path):
    """Files written before railsim stored a checksum still load (decision: warn, not refuse)."""
    r = hand_result()
    r.to_xarray(outputs=True).to_netcdf(tmp_path / "old.nc", engine="scipy")
    with pytest.warns(ResultFileWarning, match=r"old.nc: no checksum \(written before railsim stored one\)"):
        back = SimulationResult.load(tmp_path / "old.nc")
    assert same_result(back, SimulationResult.load(r.save(tmp_path / "new.nc", outputs=True)))


def test_the_checksum_covers_the_data_and_not_the_storage():
    r = hand_result()
    a = checksum(r.to_xarray())
    assert a == checksum(r.to_xarray())
    r.x[5, 1] = np.nextafter(r.x[5, 1], 2.0)  # one ulp
    assert checksum(r.to_xarray()) != a
    r.attrs["aero"] = "steady"
    b = checksum(r.to_xarray())
    ds = r.to_xarray()
    ds.attrs[CHECKSUM_ATTR] = "sha256:whatever"  # the checksum attribute itself is left out
    assert checksum(ds) == b


# -- 3. partial runs beside complete results; empty arguments ----------------------------------------------------


def test_a_flange_stop_keeps_a_complete_result_and_writes_the_partial_one_beside_it(capsys, tmp_path):
    out = tmp_path / "X.nc"
    hand_result().save(out)
    before = out.read_bytes()
    rc, stdout, err = run_main(capsys, *FLANGE, "--out", str(out), "--json")
    line = one_line_error(rc, err, EXIT_NUMERICAL, "stopped early (flange): y_w")
    partial = tmp_path / "X.partial.nc"
    assert line.endswith(f"(the partial result is in {partial}; {out} (a complete result) is kept)"), line
    assert json.loads(stdout)["out"] == str(partial)
    assert out.read_bytes() == before
    stopped = SimulationResult.load(partial)
    assert stopped.status == "flange" and stopped.partial and 0.2 < stopped.t[-1] < 0.5
    assert files_under(tmp_path) == {"X.nc", "X.partial.nc"}
    # a partial result in X.nc is replaced by the newer partial run; a file that is not a result is kept
    shutil.move(partial, out)
    rc, _, err = run_main(capsys, *FLANGE, "--out", str(out))
    assert one_line_error(rc, err, EXIT_NUMERICAL, "").endswith(f"(the partial result is in {out})")
    assert files_under(tmp_path) == {"X.nc"} and SimulationResult.load(out).status == "flange"
    out.write_text("my notes\n")
    rc, _, err = run_main(capsys, *FLANGE, "--out", str(out))
    assert one_line_error(rc, err, EXIT_NUMERICAL, f"{out} (not a readable result) is kept")
    assert out.read_text() == "my notes\n" and SimulationResult.load(partial).status == "flange"


def test_an_interrupted_run_keeps_a_complete_result(capsys, tmp_path, monkeypatch):
    """The run is stopped as SIGINT stops it (status ``interrupted``, the rows so far); here after 0.2 s."""
    import railsim.running.simulate as running

    real = running.simulate

    def interrupted(model, **kw):
        res = real(model, **{**kw, "t_end": 0.2})
        res.status, res.message = "interrupted", f"interrupted at t = {res.t[-1]:.4g} s"
        return res

    monkeypatch.setattr(running, "simulate", interrupted)
    out = tmp_path / "X.nc"
    hand_result().save(out)
    before = out.read_bytes()
    rc, _, err = run_main(capsys, *SHORT_OK, "--out", str(out))
    assert rc == EXIT_INTERRUPTED and err.count("\n") == 1, err
    assert err.strip() == (
        f"railsim simulate: interrupted at t = 0.2 s; the partial result is in {tmp_path / 'X.partial.nc'}; "
        f"{out} (a complete result) is kept"
    )
    assert out.read_bytes() == before
    assert SimulationResult.load(tmp_path / "X.partial.nc").status == "interrupted"


@pytest.mark.slow
def test_sigint_keeps_a_complete_result(tmp_path):
    """The real thing: SIGINT during a long run whose --out holds a complete result."""
    out = tmp_path / "X.nc"
    hand_result().save(out)
    before = out.read_bytes()
    p = subprocess.Popen(
        [RAILSIM, "simulate", "--speed", "300", "--t-end", "3000", "--output-dt", "0.01", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    seen = b""
    while b" s/s)" not in seen:  # the progress line: a chunk of the run is done
        chunk = os.read(p.stderr.fileno(), 256)
        if not chunk:
            break
        seen += chunk
    assert p.poll() is None, seen.decode(errors="replace")
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    last = err.decode().replace("\r", "\n").strip().splitlines()[-1]
    assert p.returncode == EXIT_INTERRUPTED, last
    assert last.endswith(f"the partial result is in {tmp_path / 'X.partial.nc'}; {out} (a complete result) is kept")
    assert out.read_bytes() == before and files_under(tmp_path) == {"X.nc", "X.partial.nc"}
    assert SimulationResult.load(tmp_path / "X.partial.nc").status == "interrupted"


@pytest.mark.parametrize(
    "extra, fragment",
    [
        (["--out", ""], "--out: empty path"),
        (["--out", "  "], "--out: empty path"),
        (["--plot", ""], "--plot: empty path"),
        (["--out", "", "--compress"], "--out: empty path"),
        (["--window", "0"], "--window must be positive, got 0"),
        (["--window", "-2"], "--window must be positive, got -2"),
        (["--window", "nan"], "--window must be positive, got nan"),
    ],
)
def test_empty_outputs_and_a_non_positive_window_are_usage_errors(capsys, tmp_path, monkeypatch, extra, fragment):
    monkeypatch.chdir(tmp_path)
    rc, out, err = run_main(capsys, *SHORT_OK, *extra)
    one_line_error(rc, err, EXIT_USAGE, fragment)
    assert out == "" and files_under(tmp_path) == set()


# -- 4. and 5. directories left behind, full disks ---------------------------------------------------------------


@pytest.fixture()
def full_disk_under(monkeypatch):
    """``full_disk_under(d, after=0)``: every fsync of a file under ``d`` after the first ``after`` fails, ENOSPC.

    A full disk shows at the latest when the data are flushed; the writes of
    other files (a model cache, say) are left alone.
    """
    real = os.fsync

    def install(d: Path, after: int = 0) -> None:
        calls = {"n": 0}

        def fsync(fd: int) -> None:
            if os.readlink(f"/proc/self/fd/{fd}").startswith(str(d.resolve())):
                calls["n"] += 1
                if calls["n"] > after:
                    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            real(fd)

        monkeypatch.setattr(os, "fsync", fsync)

    if not Path("/proc/self/fd").is_dir():
        pytest.skip("needs /proc/self/fd")
    return install


def test_atomic_write_names_the_target_and_removes_what_it_created(tmp_path, full_disk_under):
    target = tmp_path / "new" / "sub" / "x.txt"
    assert atomic_write(target, b"\x00\x01") == target and target.read_bytes() == b"\x00\x01"
    shutil.rmtree(tmp_path / "new")
    (tmp_path / "kept").mkdir()
    full_disk_under(tmp_path)
    for t, content in [(target, "text"), (tmp_path / "kept" / "a" / "y.txt", b"bytes")]:
        with pytest.raises(OSError) as info:
            atomic_write(t, content)
        assert info.value.errno == errno.ENOSPC and info.value.filename == str(t)
        assert info.value.strerror == "cannot write (No space left on device); nothing was written"
    assert files_under(tmp_path) == {"kept"}  # no temporary file, no directory made for the targets


@pytest.mark.parametrize("compress", [False, True], ids=["netcdf3", "compressed"])
def test_a_full_disk_names_the_file_and_leaves_nothing(capsys, tmp_path, full_disk_under, compress):
    full_disk_under(tmp_path)
    out = tmp_path / "new" / "sub" / "x.nc"
    rc, _, err = run_main(capsys, *SHORT_OK, "--out", str(out), *(["--compress"] if compress else []))
    one_line_error(rc, err, EXIT_INPUT, f"{out}: cannot write (No space left on device); nothing was written")
    assert files_under(tmp_path) == set()


def test_a_plot_directory_made_for_a_failed_command_is_removed(capsys, tmp_path, full_disk_under):
    full_disk_under(tmp_path, after=1)  # the first figure is written, the second finds the disk full
    plots = tmp_path / "new" / "plots"
    rc, _, err = run_main(capsys, *SHORT_OK, "--plot", str(plots))
    one_line_error(rc, err, EXIT_INPUT, f"{plots / 'spectrum_y_w1.png'}: cannot write (No space left on device)")
    assert files_under(tmp_path) == set()
    (tmp_path / "mine").mkdir()  # an existing directory stays, with the figures complete before the failure
    full_disk_under(tmp_path, after=1)
    rc, _, err = run_main(capsys, *SHORT_OK, "--plot", str(tmp_path / "mine"))
    assert rc == EXIT_INPUT and files_under(tmp_path) == {"mine", "mine/time_histories.png"}, err


FULL_DISK_SCRIPT = """
set -e
mount -t tmpfs -o size=100k tmpfs "$1"
shift
d="$1"
shift
"$@" --out "$d/new/run.nc" --compress > /dev/null 2> "$d/../err" || echo $? > "$d/../rc"
find "$d" -mindepth 1 > "$d/../left"
"""


@pytest.mark.slow
def test_a_compressed_result_on_a_really_full_disk_is_one_line_not_a_crash(tmp_path):
    """A 100 kB tmpfs in a private mount namespace (root or user namespaces needed, else skipped).

    Before: HDF5 wrote straight to the disk; every later call failed, h5netcdf closed the file again when
    collected and h5py crashed the interpreter (exit 139, hundreds of lines of tracebacks).
    """
    if shutil.which("unshare") is None:
        pytest.skip("no unshare")
    mnt = tmp_path / "disk"
    mnt.mkdir()
    probe = subprocess.run(["unshare", "-rm", "true"], capture_output=True)
    if probe.returncode != 0:
        pytest.skip("cannot make a mount namespace here")
    r = subprocess.run(
        ["unshare", "-rm", "sh", "-c", FULL_DISK_SCRIPT, "sh", str(mnt), str(mnt), RAILSIM, *SHORT_OK],
        capture_output=True,
        text=True,
        timeout=600,
    )
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip()}")
    err = (tmp_path / "err").read_text()
    assert (tmp_path / "rc").read_text().strip() == str(EXIT_INPUT), err
    one_line_error(EXIT_INPUT, err, EXIT_INPUT, f"{mnt}/new/run.nc: cannot write (No space left on device)")
    assert (tmp_path / "left").read_text() == ""  # no temporary file, no directory new/


# -- 6. the layout (issue 25): tidy time series, parameters as variables with units, old files still load ------


def old_layout(r: SimulationResult) -> xr.Dataset:
    """The Dataset railsim wrote before issue 25, with its checksum: the state names as a coordinate ``state`` (an
    orphan dimension: ``to_dataframe()`` gave n_times x n_states rows), the parameters as file attributes
    ``param_<name>`` without units, states without ``long_name`` (checked equal to the files of commit 7cd96ff's
    code, its parent, when this test was written)."""
    coords = {"time": ("time", r.t, {"units": "s"}), "state": ("state", list(r.state_names))}
    role = {"state_kind": "state", "body": "", "dof": "", "spin": 0}  # states of no declared body
    data = {
        n: (("time",), r.x[:, k], {"units": r.state_units[k], "kind": "state", **role})
        for k, n in enumerate(r.state_names)
    }
    for j, name in enumerate(r.output_names):
        attrs = {"units": r.output_units[j], "long_name": r.output_descriptions[j], "kind": "output"}
        data[name] = (("time",), r.y[:, j], attrs)
    coords["event"] = ("event", np.arange(r.event_t.size))
    data["event_t"] = (("event",), r.event_t, {"units": "s"})
    data["event_x"] = (("event", "state"), r.event_x)
    index = {"long_name": "index into the events of the run"}
    data["event_index"] = (("event",), r.event_index.astype(np.int32), index)
    attrs = {
        "status": r.status, "partial": int(r.partial), "message": r.message, "method": r.method, "wall_s": r.wall_s,
        "model_hash": r.model_hash, "bodies": "[]", **{f"param_{k}": float(v) for k, v in r.params.items()}, **r.attrs,
    }  # fmt: skip
    ds = xr.Dataset(data, coords=coords, attrs=attrs)
    ds.attrs[CHECKSUM_ATTR] = checksum(ds)
    return ds


def test_a_run_without_events_is_one_row_per_time_step(tmp_path):
    r = hand_result()
    r.event_t, r.event_x, r.event_index = np.zeros(0), np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    path = r.save(tmp_path / "run.nc", outputs=True)
    with xr.open_dataset(path, engine="scipy") as ds:
        assert dict(ds.sizes) == {"time": 200}
        frame = ds.to_dataframe()
        assert ds.attrs["state_names"] == "q dq s"
    assert len(frame) == 200 and frame.index.name == "time"
    np.testing.assert_array_equal(frame["dq"].to_numpy(), r.x[:, 1])
    assert (frame["V"] == 27.7).all()  # a parameter is a constant column, not a dimension


def test_time_series_are_over_time_only_and_parameters_are_scalars_with_units(tmp_path):
    r = hand_result()
    r.param_info = {"V": {"unit": "m/s", "description": "speed"}, "m": {"unit": "kg", "description": "mass"}}
    ds = r.to_xarray(outputs=True)
    assert "state" not in ds.variables  # the names are the attribute state_names, not a coordinate
    for name in ("q", "dq", "s", "Q", "YQ"):
        assert ds[name].dims == ("time",) and ds[name].attrs["long_name"], name
    assert ds["q"].attrs["long_name"] == "state q" and ds["dq"].attrs["units"] == "m/s"  # no declared roles here
    assert not [k for k in ds.attrs if k.startswith("param_")]
    assert ds["m"].dims == () and float(ds["m"]) == 1.5 and ds["m"].attrs["units"] == "kg"
    assert ds["m"].attrs["kind"] == "parameter" and ds["m"].attrs["long_name"] == "mass"
    assert ds["V"].attrs["units"] == "m/s" and ds["V"].attrs["speed_kmh"] == pytest.approx(27.7 * 3.6, rel=1e-15)
    assert ds["V"].attrs["long_name"] == "vehicle speed, 99.72 km/h"
    assert ds.attrs["title"].startswith("railsim run: 99.72 km/h (V = 27.7 m/s), aero none, contact S1002/60E1 1:40")
    back = SimulationResult.load(r.save(tmp_path / "run.nc", outputs=True))
    assert back.params == r.params and back.param_info["m"] == {"unit": "kg", "description": "mass", "source": ""}
    assert back.state_descriptions == ["state q", "state dq", "state s"]
    assert "title" not in back.attrs and "state_names" not in back.attrs  # made again when saved


def test_a_parameter_named_like_a_state_or_output_is_refused():
    r = hand_result()
    r.params["YQ"] = 1.0
    with pytest.raises(InputError, match="a parameter named 'YQ' and another variable of that name"):
        r.to_xarray(outputs=True)
    r.params.pop("YQ")
    r.state_names = ["q", "d q", "s"]
    with pytest.raises(InputError, match="cannot be empty or hold white space"):
        r.to_xarray()


@pytest.mark.parametrize("engine", ["scipy", "h5netcdf"])
def test_files_of_the_old_layout_still_load(tmp_path, engine):
    r = hand_result()
    path = tmp_path / "old.nc"
    old = old_layout(r)
    old.to_netcdf(path, engine=engine)
    with xr.open_dataset(path, engine=engine) as ds:
        assert ds.sizes["state"] == 3 and len(ds.to_dataframe()) == 200 * 3 * 2  # what issue 25 was about
    with warnings.catch_warnings():
        warnings.simplefilter("error", ResultFileWarning)  # its checksum verifies
        back = SimulationResult.load(path)
    assert same_result(back, r) and back.state_units == r.state_units and back.event_index.tolist() == [0, 1]
    assert back.param_info == {}  # the old layout has no units for parameters
    del old.attrs[CHECKSUM_ATTR]
    old.to_netcdf(tmp_path / "older.nc", engine=engine)
    with pytest.warns(ResultFileWarning, match="no checksum"):
        assert same_result(SimulationResult.load(tmp_path / "older.nc"), r)
    # saved again, an old file gets the new layout with the same data
    again = SimulationResult.load(back.save(tmp_path / "new.nc", outputs=True))
    assert same_result(again, r) and "state" not in again.to_xarray().variables


def test_a_file_without_its_state_names_is_damaged(tmp_path):
    ds = hand_result().to_xarray()
    del ds.attrs["state_names"]
    ds.attrs[CHECKSUM_ATTR] = checksum(ds)
    ds.to_netcdf(tmp_path / "x.nc", engine="scipy")
    with pytest.raises(ResultFileError, match="a railsim result without the state names or the time variable"):
        SimulationResult.load(tmp_path / "x.nc")
    ds = hand_result().to_xarray()
    ds.attrs["state_names"] = "q dq nothing"
    ds.attrs[CHECKSUM_ATTR] = checksum(ds)
    ds.to_netcdf(tmp_path / "y.nc", engine="scipy")
    with pytest.raises(ResultFileError, match="not a consistent railsim result .nothing is not a floating-point"):
        SimulationResult.load(tmp_path / "y.nc")
