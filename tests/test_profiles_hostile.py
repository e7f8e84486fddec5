"""Property tests: hostile profile files load (and pair) or fail in one line, quickly and without warnings.

Each example mutates a reference profile file (the Manchester benchmark S1002
wheel and UIC60 rail, as SIMPACK files and as two-column text files): scaled
(mm <-> m), negated, noisy, lines dropped or duplicated, huge or non-finite
values, random bytes, truncated.  The file is then read as a wheel or a rail
and paired with the standard counterpart (``file/60E1`` or ``S1002/file``).
The property: either it works, or it raises an
:class:`~railsim.errors.InputError` whose message is one line naming the file
or the pair; no warning is emitted; every example is fast.  The examples are
derandomised (the same ones every run) and no example database is written.
"""

from __future__ import annotations

import math
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from railsim.contact.pair import ContactNotice, profile_pair
from railsim.contact.profile import RailProfile, WheelProfile
from railsim.contact.profile_io import load_profile
from railsim.errors import InputError

PROFILES = Path(__file__).resolve().parents[1].parent / "shared" / "reference" / "profiles"
WHEEL_FILE = PROFILES / "MBench_S1002_v3.prw"
RAIL_FILE = PROFILES / "MBench_UIC60_v3.prr"
#: Table points of the pairs built here (the default 3001 takes seconds per pair).
POINTS = 101
#: Wall time allowed for one example [s] (reading takes milliseconds, a pair about 0.3 s).
EXAMPLE_SECONDS = 120.0  # a guard against a hang (each example takes well under a second)

SETTINGS = settings(
    deadline=None,  # timed by the test itself, with a generous bound for a loaded machine
    database=None,  # no .hypothesis directory in the repository
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def _reference_lines() -> dict[str, list[str]]:
    """The four base files: SIMPACK wheel and rail, and the same points as two-column mm files."""
    if not (WHEEL_FILE.is_file() and RAIL_FILE.is_file()):
        pytest.skip(f"reference profiles not found in {PROFILES}")
    wheel = WHEEL_FILE.read_text(encoding="utf-8").splitlines()
    rail = RAIL_FILE.read_text(encoding="utf-8").splitlines()

    def points(lines: list[str]) -> list[tuple[float, float]]:
        out, inside = [], False
        for line in lines:
            key = line.split("!", 1)[0].strip().lower()
            if key in ("point.begin", "point.end"):
                inside = key == "point.begin"
            elif inside and key:
                y, z = key.split()[:2]
                out.append((float(y), float(z)))
        return out

    # two-column files are mm, z up: the wheel's radius increment from the flange back, the rail's height
    wheel_yz = [f"{-y:.7f} {z:.7f}" for y, z in points(wheel)[::-1]]
    rail_yz = [f"{y:.7f} {-z:.7f}" for y, z in points(rail)]
    return {"wheel.prw": wheel, "rail.prr": rail, "wheel.txt": wheel_yz, "rail.txt": rail_yz}


_BASES: dict[str, list[str]] = {}


def base_lines(name: str) -> list[str]:
    if not _BASES:
        _BASES.update(_reference_lines())
    return list(_BASES[name])


def _point(line: str) -> tuple[float, float, str] | None:
    """``(y, z, rest)`` of a point line (two leading numbers), None for any other line."""
    parts = line.replace(",", " ").split(None, 2)
    try:
        return float(parts[0]), float(parts[1]), parts[2] if len(parts) > 2 else ""
    except (ValueError, IndexError):
        return None


def _map_points(lines: list[str], f) -> list[str]:
    out = []
    for line in lines:
        p = _point(line)
        out.append(line if p is None else f(*p))
    return out


# A mutation is a tuple (name, parameters...); every index is taken modulo the number of lines.
MUTATIONS = st.one_of(
    st.tuples(st.just("scale"), st.sampled_from(["y", "z", "yz"]), st.sampled_from([1000.0, 1e-3, 25.4, 0.1])),
    st.tuples(st.just("negate"), st.sampled_from(["y", "z", "yz"])),
    st.tuples(st.just("noise"), st.floats(1e-4, 5.0), st.integers(0, 2**32 - 1)),  # std [mm], seed
    st.tuples(st.just("drop"), st.integers(0, 10**6), st.integers(1, 40)),  # first line, count
    st.tuples(st.just("duplicate"), st.integers(0, 10**6), st.integers(1, 5)),
    st.tuples(
        st.just("value"),
        st.integers(0, 10**6),
        st.sampled_from(["1e300", "-1e300", "1e20", "inf", "-inf", "nan", "1.7976931348623157e308", "1e-320", "0"]),
    ),
    st.tuples(st.just("bytes"), st.integers(0, 10**6), st.binary(min_size=1, max_size=64)),
    st.tuples(st.just("truncate"), st.integers(0, 10**6)),
    st.tuples(st.just("swap")),
    st.tuples(st.just("shift"), st.sampled_from(["y", "z"]), st.sampled_from([-1e3, -50.0, 7.5, 2e3])),
)


def mutate(lines: list[str], mutation: tuple) -> list[str] | bytes:
    """``lines`` after one mutation; random bytes make the file binary (bytes)."""
    name, *args = mutation
    n = max(len(lines), 1)
    if name == "scale":
        axes, k = args
        return _map_points(
            lines, lambda y, z, r: f"{y * (k if 'y' in axes else 1)!r} {z * (k if 'z' in axes else 1)!r} {r}"
        )
    if name == "negate":
        (axes,) = args
        return _map_points(lines, lambda y, z, r: f"{-y if 'y' in axes else y!r} {-z if 'z' in axes else z!r} {r}")
    if name == "noise":
        std, seed = args
        rng = np.random.default_rng(seed)
        return _map_points(lines, lambda y, z, r: f"{y!r} {z + rng.normal(0.0, std)!r} {r}")
    if name == "drop":
        start, count = args
        i = start % n
        return lines[:i] + lines[i + count :]
    if name == "duplicate":
        start, count = args
        i = start % n
        return lines[: i + 1] + lines[i : i + 1] * count + lines[i + 1 :]
    if name == "value":
        at, text = args
        points = [i for i, line in enumerate(lines) if _point(line) is not None]
        if not points:
            return lines
        i = points[at % len(points)]
        y, z, rest = _point(lines[i])  # type: ignore[misc]
        out = list(lines)
        out[i] = f"{y!r} {text} {rest}" if at % 2 else f"{text} {z!r} {rest}"
        return out
    if name == "bytes":
        at, junk = args
        data = "\n".join(lines).encode()
        i = at % (len(data) + 1)
        return data[:i] + junk + data[i:]
    if name == "truncate":
        (at,) = args
        return lines[: at % n]
    if name == "swap":
        return _map_points(lines, lambda y, z, r: f"{z!r} {y!r} {r}")
    if name == "shift":
        axis, d = args
        return _map_points(
            lines, lambda y, z, r: f"{y + (d if axis == 'y' else 0)!r} {z + (d if axis == 'z' else 0)!r} {r}"
        )
    raise AssertionError(name)


def _write(path: Path, content: list[str] | bytes) -> Path:
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text("\n".join(content) + "\n", encoding="utf-8")
    return path


def check_one_line(call, where: str):
    """Run ``call()``: it succeeds, or raises an InputError of one line; no warnings; within the time bound."""
    t0 = time.perf_counter()
    result = None
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a warning fails the example as an exception other than InputError
        warnings.simplefilter("ignore", ContactNotice)  # but for the notice that a canted rail is not canted again
        try:
            result = call()
        except InputError as exc:
            msg = str(exc)
            assert msg and "\n" not in msg, f"{where}: message of more than one line: {msg!r}"
            assert where in msg, f"the message does not name {where!r}: {msg!r}"
    elapsed = time.perf_counter() - t0
    assert elapsed < EXAMPLE_SECONDS, f"{where}: took {elapsed:.1f} s"
    return result


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("hostile")


_COUNTER = iter(range(10**9))


@settings(SETTINGS, max_examples=80)
@given(
    base=st.sampled_from(["wheel.prw", "rail.prr", "wheel.txt", "rail.txt"]),
    mutations=st.lists(MUTATIONS, min_size=1, max_size=3),
    as_other_kind=st.booleans(),
)
@pytest.mark.slow
def test_mutated_reference_files_pair_or_fail_in_one_line(workdir, base, mutations, as_other_kind):
    content: list[str] | bytes = base_lines(base)
    for m in mutations:
        if isinstance(content, bytes):
            break
        content = mutate(content, m)
    kind = base.split(".")[0]
    if as_other_kind:
        kind = "rail" if kind == "wheel" else "wheel"
    path = _write(workdir / f"{next(_COUNTER)}_{base}", content)
    wheel, rail = (str(path), "60E1") if kind == "wheel" else ("S1002", str(path))
    # the file name appears in every message: a profile error names the file, a geometry error the pair
    pair = check_one_line(lambda: profile_pair(wheel, rail, points=POINTS), path.name)
    if pair is not None:
        assert np.all(np.isfinite(pair.table.cubic_coefficients()))
        assert all(math.isfinite(v) for v in pair.conicity.values())


@settings(SETTINGS, max_examples=150)
@given(
    data=st.one_of(
        st.binary(max_size=2000),
        st.text(max_size=2000),
        st.lists(
            st.tuples(st.floats(allow_nan=True, allow_infinity=True), st.floats(allow_nan=True, allow_infinity=True)),
            max_size=80,
        ).map(lambda rows: "".join(f"{a!r} {b!r}\n" for a, b in rows).encode()),
    ),
    suffix=st.sampled_from([".txt", ".prw", ".prr", ".dat"]),
    kind=st.sampled_from(["wheel", "rail"]),
)
def test_arbitrary_files_load_or_fail_in_one_line(workdir, data, suffix, kind):
    path = workdir / f"{next(_COUNTER)}_random{suffix}"
    if isinstance(data, bytes):
        path.write_bytes(data)
    else:
        path.write_text(data, encoding="utf-8", errors="surrogatepass")
    profile = check_one_line(lambda: load_profile(str(path), kind), path.name)
    if profile is not None:
        assert isinstance(profile, WheelProfile if kind == "wheel" else RailProfile)


def _bad_files(workdir: Path) -> dict[str, tuple[str, Path]]:
    """A few bad files (kind, path) for the command line."""
    wheel, rail = base_lines("wheel.prw"), base_lines("rail.prr")
    files = {
        "mm_as_m": ("wheel", mutate(wheel, ("scale", "yz", 1000.0))),
        "upside_down": ("rail", mutate(rail, ("negate", "z"))),
        "noisy": ("wheel", mutate(wheel, ("noise", 0.5, 1))),
        "huge_value": ("wheel", mutate(wheel, ("value", 5, "1e300"))),
        "no_point_end": ("wheel", [line for line in wheel if line.strip() != "point.end"]),
        "wheel_as_rail": ("rail", base_lines("wheel.txt")),
        "binary": ("rail", bytes(range(256)) * 4),
        "empty": ("wheel", b""),
    }
    out = {}
    for name, (kind, content) in files.items():
        suffix = ".txt" if name == "wheel_as_rail" else (".prw" if kind == "wheel" else ".prr")
        out[name] = (kind, _write(workdir / f"cli_{name}{suffix}", content))
    return out


@pytest.mark.parametrize(
    "case", ["mm_as_m", "upside_down", "noisy", "huge_value", "no_point_end", "wheel_as_rail", "binary", "empty"]
)
def test_cli_contact_reports_a_bad_profile_file_in_one_line(workdir, capsys, case):
    from railsim.cli.main import main

    kind, path = _bad_files(workdir)[case]
    args = ["contact", "--wheel", str(path)] if kind == "wheel" else ["contact", "--rail", str(path)]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", ContactNotice)
        status = main([*args, "--points", str(POINTS)])
    err = capsys.readouterr().err
    assert status != 0
    assert err.count("\n") == 1 and path.name in err, err
