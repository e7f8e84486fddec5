"""Tests for the wheel and rail profiles: generators, readers, canting, interpolation."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from railsim.contact.profile import RailProfile, WheelProfile, cant
from railsim.contact.profile_io import load_profile, read_simpack, read_yz
from railsim.contact.standard_profiles import (
    S1002_SECTIONS,
    conical,
    rail_60e1,
    s1002,
    s1002_radius_increment_mm,
    uic60,
)

PROFILES = Path(__file__).resolve().parents[1].parent / "shared" / "reference" / "profiles"
S1002_FILE = PROFILES / "MBench_S1002_v3.prw"
UIC60_FILE = PROFILES / "MBench_UIC60_v3.prr"
INCLINATION = 1.0 / 40.0


def _need(path: Path) -> Path:
    if not path.is_file():
        pytest.skip(f"reference profile {path.name} not found in {PROFILES}")
    return path


# ---------------------------------------------------------------------------
# S1002
# ---------------------------------------------------------------------------


def test_s1002_matches_benchmark_file():
    ref = read_simpack(_need(S1002_FILE))
    assert isinstance(ref, WheelProfile) and ref.name == "MBench_S1002_v3"
    # mirror.y + inversion: flange at negative s, from the flange back (S = -69.61 mm) to S = +60 mm
    assert ref.s[0] == pytest.approx(-0.069612628, abs=1e-12)
    assert ref.s[-1] == pytest.approx(0.060, abs=1e-12)
    assert ref.height_at(-0.055) == pytest.approx(0.028, abs=1e-6)  # SIMPACK z down = +radius increment

    gen = s1002()
    keep = (np.abs(gen.slope_at(ref.s)) <= 5.0) & (ref.s <= 0.060)
    assert keep.sum() >= len(ref.s) - 2  # only the near-vertical flange back is excluded
    dev_mm = np.abs(gen.height_at(ref.s[keep]) - ref.height[keep]) * 1e3
    print(f"S1002 generator vs {S1002_FILE.name}: max deviation {dev_mm.max():.2e} mm over {keep.sum()} points")
    assert dev_mm.max() < 0.01, f"max deviation {dev_mm.max():.4f} mm at s = {ref.s[keep][dev_mm.argmax()]:.6f} m"
    # the file is the exact formula to its print precision
    exact_mm = np.abs(s1002_radius_increment_mm(ref.s[keep] * 1e3) - ref.height[keep] * 1e3)
    assert exact_mm.max() < 1e-5, f"analytic F vs file: {exact_mm.max():.2e} mm"


# Gaps left by the published 10-digit coefficients between the polynomial sections and their
# neighbours (measured: 3.65e-5 mm at S = -26 and 1.18e-4 mm at S = -35); every other bound is exact.
_PUBLISHED_GAPS_MM = {("B", "C"): 2e-4, ("C", "D"): 2e-4}


def test_s1002_section_continuity():
    for outer, inner in zip(S1002_SECTIONS[:-1], S1002_SECTIONS[1:]):
        bound = outer.lower
        assert inner.upper == bound, f"sections {outer.name}/{inner.name} do not share a bound"
        x = np.array(bound)
        gap = abs(float(outer.f(x) - inner.f(x)))
        tol = _PUBLISHED_GAPS_MM.get((outer.name, inner.name), 1e-6)
        assert gap < tol, f"S1002 {outer.name}/{inner.name} at S = {bound} mm: gap {gap:.3e} mm"
        # tangency: one-sided slopes agree
        e = 1e-6
        d_out = float(outer.f(np.array(bound + e)) - outer.f(x)) / e
        d_in = float(inner.f(x) - inner.f(np.array(bound - e))) / e
        assert d_out == pytest.approx(d_in, abs=1e-4), f"slope jump at {outer.name}/{inner.name}"
    assert S1002_SECTIONS[0].upper == 60.0 and S1002_SECTIONS[-1].lower == -70.0


def test_s1002_landmarks():
    assert s1002_radius_increment_mm(-55.0) == pytest.approx(28.0, abs=1e-9)  # flange tip
    assert s1002_radius_increment_mm(0.0) == 0.0  # tape circle
    wheel = s1002()
    assert wheel.height_at(0.0) == pytest.approx(0.0, abs=1e-12)
    assert wheel.height_at(-0.055) == pytest.approx(0.028, abs=1e-9)
    assert wheel.flange_back == 0.070 and wheel.nominal_radius == 0.46
    assert wheel.radius_at(0.0) == pytest.approx(0.46)
    assert np.allclose(np.diff(wheel.s), 5e-5)
    # radius increases monotonically from the tape circle over the flange root up to the flange tip
    sel = (wheel.s <= 0.0) & (wheel.s >= -0.055)
    assert np.all(np.diff(wheel.height[sel]) < 0.0)
    # field side falls away: section A slope 1/15
    assert wheel.slope_at(0.045) == pytest.approx(-1.0 / 15.0, rel=1e-6)
    # flange tip circle R12 (convex) and the concave tread near the tape circle
    assert wheel.curvature_at(-0.055) == pytest.approx(-1.0 / 0.012, rel=1e-3)
    assert wheel.curvature_at(0.0) > 0.0
    with pytest.raises(ValueError, match="S1002"):
        s1002_radius_increment_mm(-71.0)


# ---------------------------------------------------------------------------
# 60E1 / UIC60
# ---------------------------------------------------------------------------


def test_60e1_geometry():
    rail = rail_60e1()
    assert rail.height.max() == pytest.approx(0.0, abs=1e-15)
    assert np.allclose(rail.height, rail.height_at(-rail.u))  # symmetric
    assert rail.u[-1] == pytest.approx(0.036 + (0.020 - 0.0142596) / 20.0, abs=2e-6)
    assert rail.height[0] == pytest.approx(-0.020, abs=1e-12)
    # head width 72 mm at the R13/flank tangency, 14.26 mm below the top
    right = rail.u > 0.030
    width = 2.0 * np.interp(0.0142596, -rail.height[right], rail.u[right])
    assert width == pytest.approx(0.072, abs=1e-6)
    # crown / side / corner radii and the 1:20 flank
    assert rail.curvature_at(0.0) == pytest.approx(-1 / 0.300, rel=1e-4)
    assert rail.curvature_at(0.018) == pytest.approx(-1 / 0.080, rel=1e-4)
    assert rail.curvature_at(0.031) == pytest.approx(-1 / 0.013, rel=1e-3)
    assert rail.slope_at(0.0362) == pytest.approx(-20.0, rel=1e-3)
    assert uic60().name == "UIC60" and np.array_equal(uic60().height, rail.height)


def _symmetry_axis_uncanted(u: np.ndarray, h: np.ndarray) -> float:
    """Lateral position of the symmetry axis of an (uncanted) head from equal-height point pairs."""
    top = int(np.argmax(h))
    mids = []
    for depth in np.linspace(0.5e-3, 12e-3, 24):
        level = h[top] - depth
        left = np.interp(level, h[: top + 1], u[: top + 1])
        right = np.interp(level, h[top:][::-1], u[top:][::-1])
        mids.append(0.5 * (left + right))
    assert np.ptp(mids) < 1e-6, "reference rail head is not symmetric after un-canting"
    return float(np.mean(mids))


def test_60e1_canted_matches_benchmark_file():
    ref = read_simpack(_need(UIC60_FILE))
    assert isinstance(ref, RailProfile)
    assert ref.height.max() == pytest.approx(0.0, abs=1e-7)  # origin at the top of the canted head

    # Un-cant the file about its origin to find the head centre line from the symmetry axis.
    a = math.atan(INCLINATION)
    ca, sa = math.cos(a), math.sin(a)
    yu = ca * ref.u + sa * ref.height
    hu = -sa * ref.u + ca * ref.height
    axis = _symmetry_axis_uncanted(yu, hu)
    h_axis = float(RailProfile("uncanted", yu, hu).height_at(axis))
    centre_u = ca * axis - sa * h_axis  # head-centre crown point in the file's (canted) frame

    rail = rail_60e1()
    u_c, h_c = cant(rail, INCLINATION)  # rotated about the crown point, highest point at height 0
    # geometry predicts the crown point 300 mm * sin(atan(1/40)) towards the track centre from the top
    predicted = -0.300 * math.sin(a)
    assert centre_u == pytest.approx(predicted, abs=1e-5), f"file head centre at {centre_u * 1e3:.4f} mm"

    canted = RailProfile("60E1 canted", u_c + centre_u, h_c)
    keep = (np.abs(ref.slope_at(ref.u)) < 5.0) & (ref.u >= canted.u[0]) & (ref.u <= canted.u[-1])
    assert keep.sum() > 250
    dev_mm = np.abs(canted.height_at(ref.u[keep]) - ref.height[keep]) * 1e3
    print(f"60E1 canted 1:40 vs {UIC60_FILE.name}: max deviation {dev_mm.max():.2e} mm over {keep.sum()} points")
    assert dev_mm.max() < 0.05, f"max deviation {dev_mm.max():.4f} mm at u = {ref.u[keep][dev_mm.argmax()]:.6f} m"

    # Without the symmetry-axis alignment (both origins at the highest point) it still agrees to 0.05 mm.
    u_t, h_t = cant(rail, INCLINATION, origin="top")
    top_dev = np.abs(RailProfile("t", u_t, h_t).height_at(ref.u[keep]) - ref.height[keep]).max() * 1e3
    assert top_dev < 0.05, f"top-referenced max deviation {top_dev:.4f} mm"


def test_cant_rotates_by_atan_inclination():
    rail = rail_60e1()
    a = math.atan(INCLINATION)
    crown = int(np.argmin(np.abs(rail.u)))
    assert rail.u[crown] == 0.0

    u_t, h_t = cant(rail, INCLINATION, origin="top")
    # the highest point (located on the spline, between samples) is at 0; samples lie at or just below it
    assert h_t.max() <= 0.0 and h_t.max() == pytest.approx(0.0, abs=1e-9)
    # the crown's top point moves towards the track centre (negative u), by R300 sin(a), and drops
    assert u_t[crown] == pytest.approx(-0.300 * math.sin(a), abs=2e-6)
    assert h_t[crown] == pytest.approx(-0.300 * (1 - math.cos(a)), abs=1e-8)
    # the field side goes up relative to the gauge side
    left = int(np.argmin(np.abs(rail.u + 0.03)))
    right = rail.u.size - 1 - left  # mirror point, same uncanted height
    assert h_t[right] - h_t[left] == pytest.approx(math.sin(a) * (rail.u[right] - rail.u[left]), rel=1e-9)
    assert h_t[right] > h_t[left]

    # default origin: rotation about the crown point, only the height re-referenced
    u_c, h_c = cant(rail, INCLINATION)
    assert u_c[crown] == 0.0
    assert h_c.max() <= 0.0 and h_c.max() == pytest.approx(0.0, abs=1e-9)
    assert np.allclose(u_c - u_c[crown], u_t - u_t[crown]) and np.allclose(h_c, h_t)
    # a rigid rotation: chord directions turn by exactly atan(inclination)
    d0 = np.arctan2(np.diff(rail.height), np.diff(rail.u))
    d1 = np.arctan2(np.diff(h_c), np.diff(u_c))
    assert np.allclose(d1 - d0, a, atol=1e-12)
    assert np.all(np.diff(u_c) > 0)  # still a function of u
    u0, h0 = cant(rail, 0.0)
    assert np.allclose(u0, rail.u) and np.allclose(h0, rail.height)
    with pytest.raises(ValueError, match="origin"):
        cant(rail, INCLINATION, origin="bottom")  # type: ignore[arg-type]


# ---------------------------------------------------------------------------
# Conical wheel and the profile classes
# ---------------------------------------------------------------------------


def test_conical():
    w = conical(0.2)
    assert w.s[0] == pytest.approx(-0.070) and w.s[-1] == pytest.approx(0.050)
    assert w.height_at(0.0) == pytest.approx(0.0, abs=1e-15)
    assert w.height_at(-0.01) == pytest.approx(0.002)  # radius grows towards the flange side
    assert w.slope_at(0.02) == pytest.approx(-0.2)
    assert w.curvature_at(0.01) == pytest.approx(0.0, abs=1e-9)
    assert isinstance(w.height_at(0.01), float)
    assert w.height_at(np.array([0.0, 0.01])).shape == (2,)


def test_profile_validation_messages():
    s = np.linspace(-0.05, 0.05, 20)
    with pytest.raises(ValueError, match=r"WheelProfile 'w': s must be strictly increasing"):
        WheelProfile("w", s[::-1], np.zeros(20))
    with pytest.raises(ValueError, match=r"WheelProfile 'w': height contains non-finite"):
        WheelProfile("w", s, np.r_[np.zeros(19), np.nan])
    with pytest.raises(ValueError, match=r"RailProfile 'r': u and height differ in length"):
        RailProfile("r", s, np.zeros(19))
    with pytest.raises(ValueError, match=r"RailProfile 'r': u needs at least 10 points"):
        RailProfile("r", s[:5], np.zeros(5))
    with pytest.raises(ValueError, match=r"nominal_radius"):
        WheelProfile("w", s, np.zeros(20), nominal_radius=-1.0)
    with pytest.raises(ValueError) as info:
        RailProfile("r", np.r_[s[:10], s[9:]], np.zeros(21))
    assert "\n" not in str(info.value)
    p = RailProfile("r", s, s**2)
    assert not p.u.flags.writeable
    with pytest.raises(AttributeError):
        p.name = "x"  # type: ignore[misc]


# ---------------------------------------------------------------------------
# Readers
# ---------------------------------------------------------------------------

_S_MM = np.linspace(-30.0, 30.0, 25)
_H_MM = 0.002 * _S_MM**2 - 0.05 * _S_MM  # height(0) = 0


def _write(path: Path, rows, header: str = "") -> Path:
    path.write_text(header + "".join(rows), encoding="utf-8")
    return path


def test_read_yz_units_orientation_order_comments(tmp_path):
    rows = [f"{s:.6f} {h:.6f}\n" for s, h in zip(_S_MM, _H_MM)]
    base = read_yz(_write(tmp_path / "a.txt", rows, "# mm, z up\n\n"), kind="wheel")
    assert isinstance(base, WheelProfile) and base.name == "a"
    assert np.allclose(base.s, _S_MM * 1e-3) and np.allclose(base.height, _H_MM * 1e-3, atol=1e-12)
    assert base.flange_back == pytest.approx(0.030)

    m_rows = [f"{s / 1e3:.9f}, {h / 1e3:.9f}   ! metres, comma separated\n" for s, h in zip(_S_MM, _H_MM)]
    in_m = read_yz(_write(tmp_path / "b.csv", m_rows, "! comment line\n"), units="m")
    assert np.allclose(in_m.s, base.s) and np.allclose(in_m.height, base.height, atol=1e-12)

    down = [f"{s:.6f}\t{-h:.6f}\n" for s, h in zip(_S_MM, _H_MM)]
    z_down = read_yz(_write(tmp_path / "c.txt", down), z="down", kind="rail")
    assert isinstance(z_down, RailProfile) and np.allclose(z_down.height, _H_MM * 1e-3, atol=1e-12)

    rev = read_yz(_write(tmp_path / "d.txt", rows[::-1]))
    assert np.all(np.diff(rev.s) > 0) and np.allclose(rev.height, base.height, atol=1e-12)

    dup = read_yz(_write(tmp_path / "e.txt", rows[:5] + rows[4:]))
    assert np.array_equal(dup.s, base.s)

    mirrored = read_yz(_write(tmp_path / "f.txt", [f"{-s:.6f} {h:.6f}\n" for s, h in zip(_S_MM, _H_MM)]), mirror=True)
    assert np.allclose(mirrored.s, base.s) and np.allclose(mirrored.height, base.height, atol=1e-12)


def test_read_yz_wheel_reference_shift(tmp_path):
    # file lateral origin 1 mm outside the flange back, heights offset by 5 mm
    rows = [f"{s + 31.0:.6f} {h + 5.0:.6f}\n" for s, h in zip(_S_MM, _H_MM)]
    path = _write(tmp_path / "w.txt", rows)
    w = read_yz(path, flange_back=0.030, nominal_radius=0.43)
    assert np.allclose(w.s, _S_MM * 1e-3) and w.flange_back == 0.030 and w.nominal_radius == 0.43
    assert w.height_at(0.0) == pytest.approx(0.0, abs=1e-12)
    assert np.allclose(w.height, _H_MM * 1e-3, atol=1e-9)
    with pytest.raises(ValueError, match=r"w\.txt: tape circle s = 0 outside"):
        read_yz(path)  # the file's origin is outside the profile: flange_back is needed
    r = read_yz(path, kind="rail")  # rails are taken as given
    assert np.allclose(r.height, (_H_MM + 5.0) * 1e-3)


def test_read_yz_errors(tmp_path):
    rows = [f"{s:.6f} {h:.6f}\n" for s, h in zip(_S_MM, _H_MM)]
    bad = rows[:10] + ["1.0 abc\n"] + rows[10:]
    with pytest.raises(ValueError) as info:
        read_yz(_write(tmp_path / "bad.txt", bad, "# header\n"))
    msg = str(info.value)
    assert "\n" not in msg and "bad.txt" in msg and "line 12: expected two numbers, got '1.0 abc'" in msg
    with pytest.raises(ValueError, match=r"line 3: expected two numbers, got '1 2 3'"):
        read_yz(_write(tmp_path / "three.txt", rows[:2] + ["1 2 3\n"] + rows[2:]))
    zigzag = rows[:12] + [rows[5]] + rows[12:]
    with pytest.raises(ValueError, match=r"zig\.txt: line \d+: lateral coordinate not monotonic"):
        read_yz(_write(tmp_path / "zig.txt", zigzag))
    with pytest.raises(ValueError, match=r"short\.txt: needs at least 10"):
        read_yz(_write(tmp_path / "short.txt", rows[:4]))
    with pytest.raises(ValueError, match="units"):
        read_yz(_write(tmp_path / "u.txt", rows), units="inch")  # type: ignore[arg-type]


def _simpack_text(rows, *, type_: int, mirror_y: int, inversion: int, factor: float, mirror_z: int = 0) -> str:
    return (
        "! synthetic SIMPACK profile\n"
        "  header.begin\n"
        "    version = 1 ! Version flag\n"
        f"    type = {type_} ! 0=rail, 1=wheel\n"
        "  header.end\n"
        "  spline.begin\n"
        "    comment = 'synthetic' ! Comment\n"
        "    shift.y = +0.0\n"
        "    shift.z = +0.0\n"
        "    bound.y.min = +1.0\n"
        "    bound.y.max = +0.0\n"
        f"    mirror.y = {mirror_y}\n"
        f"    mirror.z = {mirror_z}\n"
        f"    inversion = {inversion}\n"
        "!   units.len = 'mm'\n"
        f"    units.len.f = {factor:+.15e}\n"
        "    point.begin\n"
        "    ! y z weight\n"
        "!9.9999E+01 1.0E+00\n" + "".join(rows) + "    point.end\n"
        "  spline.end\n"
    )


def test_read_simpack_mirror_inversion_units(tmp_path):
    # wheel stored like the benchmark: raw y = -S, listed from the flange side, z down = radius increment
    raw = [f"{-s:.7E}\t{h:.7E}\t1.0\n" for s, h in zip(_S_MM[::-1], _H_MM[::-1])]
    p = tmp_path / "w.prw"
    p.write_text(_simpack_text(raw, type_=1, mirror_y=1, inversion=1, factor=1000.0), encoding="utf-8")
    w = read_simpack(p)
    assert isinstance(w, WheelProfile) and w.name == "w"
    assert np.allclose(w.s, _S_MM * 1e-3) and np.allclose(w.height, _H_MM * 1e-3, atol=1e-12)

    # without mirror.y the flange would end up on the field side
    p2 = tmp_path / "w2.prw"
    p2.write_text(_simpack_text(raw, type_=1, mirror_y=0, inversion=1, factor=1000.0), encoding="utf-8")
    assert np.allclose(read_simpack(p2).height_at(_S_MM * -1e-3), _H_MM * 1e-3, atol=1e-12)

    # rail in metres, z down -> height = -z; mirror.z flips it back
    rrows = [f"{s / 1e3:.9E} {-h / 1e3:.9E}\n" for s, h in zip(_S_MM, _H_MM)]
    pr = tmp_path / "r.prr"
    pr.write_text(_simpack_text(rrows, type_=0, mirror_y=0, inversion=0, factor=1.0), encoding="utf-8")
    r = read_simpack(pr)
    assert isinstance(r, RailProfile) and np.allclose(r.height, _H_MM * 1e-3, atol=1e-12)
    pz = tmp_path / "rz.prr"
    pz.write_text(_simpack_text(rrows, type_=0, mirror_y=0, inversion=0, factor=1.0, mirror_z=1), encoding="utf-8")
    assert np.allclose(read_simpack(pz).height, -_H_MM * 1e-3, atol=1e-12)
    # units override: these metres read as mm span 0.06 mm, far too narrow for a profile
    assert np.allclose(read_simpack(pr, units="m").u, _S_MM * 1e-3)
    with pytest.raises(
        ValueError, match=r"r\.prr: the profile spans only 0\.06 mm laterally.*metres read as millimetres"
    ):
        read_simpack(pr, units="mm")
    with pytest.raises(ValueError, match=r"r\.prr: file is a rail profile"):
        read_simpack(pr, kind="wheel")

    broken = tmp_path / "broken.prr"
    lines = _simpack_text(rrows, type_=0, mirror_y=0, inversion=0, factor=1.0).splitlines(keepends=True)
    at = next(i for i, t in enumerate(lines) if t.strip() == "point.begin") + 4
    lines.insert(at, "1.0 oops\n")
    broken.write_text("".join(lines), encoding="utf-8")
    with pytest.raises(ValueError, match=rf"broken\.prr: line {at + 1}: expected 2 or 3 numbers, got '1.0 oops'"):
        read_simpack(broken)


def test_read_simpack_benchmark_rail_mapping():
    ref = read_simpack(_need(UIC60_FILE))
    # canted 1:40, z down in the file: the field side (+y) of the head is higher than the gauge side
    assert ref.height_at(0.020) > ref.height_at(-0.035)
    assert -0.044 < ref.u[0] < -0.043 and 0.030 < ref.u[-1] < 0.031


# ---------------------------------------------------------------------------
# load_profile
# ---------------------------------------------------------------------------


def test_load_profile_names(tmp_path):
    w = load_profile("S1002", "wheel")
    assert isinstance(w, WheelProfile) and w.name == "S1002"
    assert load_profile("s1002", "wheel").s.size == w.s.size
    c = load_profile("conical:0.15", "wheel")
    assert c.slope_at(0.0) == pytest.approx(-0.15)
    assert load_profile("60E1", "rail").name == "60E1"
    assert load_profile("UIC60", "rail").name == "UIC60"
    yz = _write(tmp_path / "p.dat", [f"{s:.6f} {h:.6f}\n" for s, h in zip(_S_MM, _H_MM)])
    assert np.allclose(load_profile(str(yz), "rail").u, _S_MM * 1e-3)
    if S1002_FILE.is_file():
        assert load_profile(str(S1002_FILE), "wheel").height_at(-0.055) == pytest.approx(0.028, abs=1e-6)


def test_load_profile_errors():
    with pytest.raises(ValueError) as info:
        load_profile("S1003", "wheel")
    msg = str(info.value)
    assert "S1002" in msg and "conical:<lambda>" in msg and "path" in msg and "\n" not in msg
    with pytest.raises(ValueError, match=r"60E1, UIC60"):
        load_profile("nonsense", "rail")
    with pytest.raises(ValueError, match=r"is a wheel profile"):
        load_profile("S1002", "rail")
    with pytest.raises(ValueError, match=r"is a rail profile"):
        load_profile("UIC60", "wheel")
    with pytest.raises(ValueError, match=r"bad conicity"):
        load_profile("conical:abc", "wheel")
    with pytest.raises(ValueError, match="kind"):
        load_profile("S1002", "axle")  # type: ignore[arg-type]


# ---------------------------------------------------------------------------
# Hostile profile files: every failure is one line naming the file (ProfileError)
# ---------------------------------------------------------------------------


def reference_text(path: Path) -> str:
    """Text of a reference profile file (skips the test when the reference data is absent)."""
    return _need(path).read_text(encoding="utf-8")


def map_points(text: str, f) -> str:
    """SIMPACK ``text`` with each point line ``y z`` replaced by the line ``f(y, z)``."""
    out, inside = [], False
    for line in text.splitlines(keepends=True):
        key = line.split("!", 1)[0].strip().lower()
        if key in ("point.begin", "point.end"):
            inside = key == "point.begin"
        elif inside and key:
            y, z = (float(v) for v in key.split()[:2])
            line = f(y, z) + "\n"
        out.append(line)
    return "".join(out)


def yz_lines(text: str) -> list[tuple[float, float]]:
    """The points ``(y, z)`` [file units] of a SIMPACK ``text``, in file order."""
    points = []
    map_points(text, lambda y, z: points.append((y, z)) or "")
    return points


def wheel_yz_text() -> str:
    """The benchmark S1002 as a two-column file: mm, s from the flange back, z up = radius increment."""
    return "".join(f"{-y:.7f} {z:.7f}\n" for y, z in yz_lines(reference_text(S1002_FILE))[::-1])


def rail_yz_text() -> str:
    """The benchmark UIC60 as a two-column file: mm, z up."""
    return "".join(f"{y:.7f} {-z:.7f}\n" for y, z in yz_lines(reference_text(UIC60_FILE)))


def _error(path: Path, kind: str = "wheel") -> str:
    """The one-line ProfileError message of ``load_profile(path, kind)`` (raised without any warning)."""
    import warnings

    from railsim.contact.profile import ProfileError

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ProfileError) as info:
            load_profile(str(path), kind)  # type: ignore[arg-type]
    msg = str(info.value)
    assert "\n" not in msg and path.name in msg, msg
    return msg


def test_profile_error_is_an_input_error_and_a_value_error():
    from railsim.contact.profile import ProfileError
    from railsim.errors import InputError

    assert issubclass(ProfileError, InputError) and issubclass(ProfileError, ValueError)
    with pytest.raises(ProfileError):
        load_profile("S1003", "wheel")


def test_mm_declared_as_m_is_refused_before_any_large_allocation(tmp_path):
    import tracemalloc

    from railsim.contact.pair import profile_pair

    text = reference_text(S1002_FILE)
    assert "units.len.f    = +1.000000000000000e+03" in text
    p = tmp_path / "mm_as_m.prw"
    p.write_text(text.replace("units.len.f    = +1.000000000000000e+03", "units.len.f    = +1.0"), encoding="utf-8")
    tracemalloc.start()
    try:
        with pytest.raises(ValueError) as info:
            profile_pair(str(p), "60E1", points=101)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 20e6, f"peak allocation {peak / 1e6:.1f} MB"  # it used to try 9.7 GiB
    msg = str(info.value)
    assert "\n" not in msg and "mm_as_m.prw: the profile spans 129.6 m laterally" in msg
    assert "millimetres read as metres?" in msg and "units.len.f = 1 " in msg

    # the other way round: a two-column file in metres, read as mm
    m = tmp_path / "in_m.txt"
    m.write_text(
        "".join(f"{float(a) / 1e3:.9f} {float(b) / 1e3:.9f}\n" for a, b in map(str.split, wheel_yz_text().splitlines()))
    )
    assert "the profile spans only 0.1296 mm laterally" in _error(m) and "metres read as millimetres?" in _error(m)


def test_rail_with_negated_heights_is_refused(tmp_path):
    p = tmp_path / "upside_down.prr"
    p.write_text(map_points(reference_text(UIC60_FILE), lambda y, z: f"{y!r} {-z!r}"), encoding="utf-8")
    assert "the rail head points down (heights negated?)" in _error(p, "rail")
    q = tmp_path / "upside_down.txt"
    q.write_text("".join(f"{a} {-float(b)!r}\n" for a, b in map(str.split, rail_yz_text().splitlines())))
    assert "the rail head points down" in _error(q, "rail")


def test_noisy_stepped_and_spiked_wheels_are_refused(tmp_path):
    rng = np.random.default_rng(0)
    text = reference_text(S1002_FILE)
    noisy = tmp_path / "noisy.prw"
    noisy.write_text(map_points(text, lambda y, z: f"{y!r} {z + rng.normal(0.0, 0.1)!r}"), encoding="utf-8")
    msg = _error(noisy)
    assert "the profile is rough: its direction turns by" in msg and "smooth the profile" in msg
    stepped = tmp_path / "stepped.prw"
    stepped.write_text(map_points(text, lambda y, z: f"{y!r} {float(round(z))!r}"), encoding="utf-8")
    assert "the profile is rough" in _error(stepped)
    spiked = tmp_path / "spiked.prw"
    spiked.write_text(map_points(text, lambda y, z: f"{y!r} {z + 5.0 * (abs(y - 3.873) < 0.1)!r}"), encoding="utf-8")
    assert re.search(r"line \d+: the profile turns back by \d+ degrees at -3\.\d+ mm: a spike", _error(spiked))
    # 0.01 mm of noise (a good measurement) passes
    fine = tmp_path / "fine.prw"
    fine.write_text(map_points(text, lambda y, z: f"{y!r} {z + rng.normal(0.0, 0.01)!r}"), encoding="utf-8")
    assert isinstance(load_profile(str(fine), "wheel"), WheelProfile)


def test_huge_value_is_refused_without_warnings(tmp_path):
    text = reference_text(S1002_FILE)
    lines = text.splitlines(keepends=True)
    at = next(i for i, t in enumerate(lines) if t.startswith("6.9225256E+01"))
    lines[at] = "6.9225256E+01\t1e300\n"
    p = tmp_path / "huge_value.prw"
    p.write_text("".join(lines), encoding="utf-8")
    msg = _error(p)  # with warnings turned into errors
    assert f"line {at + 1}: the point (-0.0692253 m, 1e+297 m) lies more than 1 m from the origin" in msg
    r = tmp_path / "huge_value.txt"
    r.write_text(rail_yz_text().replace("\n", "\n1.0 -1e300\n", 1), encoding="utf-8")
    assert "line 2: the point (0.001 m, -1e+297 m)" in _error(r, "rail")
    # a unit factor that overflows every point
    f = tmp_path / "overflow.prw"
    f.write_text(text.replace("+1.000000000000000e+03   ! 7: Unit factor for lengths", "1e-310 !"), encoding="utf-8")
    assert "is not finite after the header's shift and unit factor" in _error(f)


def test_wheel_given_as_rail_and_rail_given_as_wheel_are_refused(tmp_path):
    w = tmp_path / "wheel.txt"
    w.write_text(wheel_yz_text(), encoding="utf-8")
    assert "wheel.txt: this looks like a wheel profile, given as the rail (a flange 21 mm wide" in _error(w, "rail")
    assert isinstance(load_profile(str(w), "wheel"), WheelProfile)
    r = tmp_path / "rail.txt"
    r.write_text(rail_yz_text(), encoding="utf-8")
    assert "rail.txt: this looks like a rail profile, given as the wheel (a head 63 mm wide" in _error(r, "wheel")
    assert isinstance(load_profile(str(r), "rail"), RailProfile)
    # SIMPACK files without the header type: told apart by their shape (z down: the wheel's flange points down)
    untyped = reference_text(S1002_FILE).replace("type          =  1", "version.2     =  1")
    p = tmp_path / "untyped.prr"
    p.write_text(untyped, encoding="utf-8")
    assert "this looks like a wheel profile, given as the rail" in _error(p, "rail")
    # with the header type the header decides
    q = tmp_path / "typed.prw"
    q.write_text(reference_text(UIC60_FILE), encoding="utf-8")
    assert "typed.prw: file is a rail profile (header type = 0), given as the wheel: give it as the rail" in _error(
        q, "wheel"
    )


def test_mirrored_and_negated_wheels_are_refused(tmp_path):
    rows = [line.split() for line in wheel_yz_text().splitlines()]
    m = tmp_path / "mirrored.txt"
    m.write_text("".join(f"{-float(a)!r} {b}\n" for a, b in rows), encoding="utf-8")
    assert "the wheel's flange is on the field side" in _error(m) and "mirror" in _error(m)
    n = tmp_path / "negated.txt"
    n.write_text("".join(f"{a} {-float(b)!r}\n" for a, b in rows), encoding="utf-8")
    assert "the wheel's flange points the wrong way (heights negated?)" in _error(n)


def test_missing_point_end_is_refused(tmp_path):
    text = reference_text(S1002_FILE)
    lines = text.splitlines(keepends=True)
    end = next(i for i, t in enumerate(lines) if t.strip() == "point.end")
    p = tmp_path / "no_end.prw"
    p.write_text("".join(lines[:end] + lines[end + 1 :]), encoding="utf-8")
    msg = _error(p)
    assert f"line {end + 1}: 'spline.end' inside the point list: point.end is missing after the last point" in msg
    assert f"(line {end})" in msg
    t = tmp_path / "truncated.prw"
    t.write_text("".join(lines[:end]), encoding="utf-8")
    assert "the point list of line 39 has no point.end: the file ends inside it (truncated?)" in _error(t)
    twice = tmp_path / "twice.prw"
    twice.write_text(text.replace("    point.begin\n", "    point.begin\n    point.begin\n"), encoding="utf-8")
    assert "line 40: a second point.begin (the first is on line 39)" in _error(twice)
    orphan = tmp_path / "orphan.prw"
    orphan.write_text(text.replace("    point.begin\n", "    point.end\n"), encoding="utf-8")
    assert "line 39: point.end without a point.begin" in _error(orphan)
    none = tmp_path / "none.prw"
    none.write_text(wheel_yz_text(), encoding="utf-8")
    assert "no point.begin ... point.end block" in _error(none)


def _utf16(text: str) -> bytes:
    return text.encode("utf-16")


@pytest.mark.parametrize(
    "name, content, fragment",
    [
        ("empty.txt", "", "the file is empty"),
        ("blank.txt", "\n  \n\t\n", "the file is empty"),
        ("binary.txt", bytes(range(256)) * 8, "not a text file (binary data, or UTF-16)"),
        ("utf16.txt", "UTF16", "not a text file"),
        ("one_point.txt", "1.0 2.0\n", "needs at least 10 data lines, found 1"),
        ("nan.txt", "NAN@5", "line 6: non-finite value in 'nan 1.0'"),
        ("inf.prw", "INF@SIMPACK", "non-finite value in"),
        ("not_monotonic.txt", "REPEAT", "lateral coordinate not monotonic"),
        ("duplicate_heights.txt", "DUPHEIGHT", "give two heights"),
        (
            "extra_columns.txt",
            "EXTRA",
            "line 1: expected two numbers, got '60.0000000 -2.6356764 1.0'; remove the extra",
        ),
        ("decimal_commas.txt", "COMMA", "line 1: '60,0000000 -2,6356764' has decimal commas; write the numbers with"),
        ("garbage.txt", "abc def\n" * 20, "line 1: expected two numbers, got 'abc def'"),
        ("long_line.txt", "1 " + "x" * 10_000 + "\n", "got '1 xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx...'"),
        ("huge.txt", "HUGE", "1000000 lines, too long for a profile file of at most 100000 points"),
        ("many_points.txt", "MANY", "150000 data lines, more than the limit of 100000 points"),
        ("many_points.prw", "MANY_SIMPACK", "150425 lines of data, more than the limit of 100000 points"),
        ("many_points_2.prw", "MANY_SIMPACK_2", "line 100044: more than 100000 points; a profile needs a few thousand"),
        ("simpack_named_txt.txt", "SIMPACK_TXT", None),
        ("duplicate_points.txt", "DUP", None),
    ],
)
def test_bad_profile_files_give_one_line(tmp_path, name, content, fragment):
    wheel = wheel_yz_text()
    rows = wheel.splitlines(keepends=True)
    special = {
        "UTF16": lambda: _utf16(wheel),
        "NAN@5": lambda: "".join(rows[:5]) + "nan 1.0\n" + "".join(rows[5:]),
        "INF@SIMPACK": lambda: reference_text(S1002_FILE).replace("6.9225256E+01\t1.5101756E+01", "inf 1"),
        "REPEAT": lambda: "".join(rows[:50] + [rows[20]] + rows[50:]),
        "DUPHEIGHT": lambda: "".join(rows[:50] + [rows[49].split()[0] + " 5.0\n"] + rows[50:]),
        "EXTRA": lambda: "".join(r.rstrip("\n") + " 1.0\n" for r in rows),
        "COMMA": lambda: wheel.replace(".", ","),
        "HUGE": lambda: "0.0 0.0\n" * 1_000_000,
        "MANY": lambda: "".join(f"{-69.0 + 129.0 * i / 150_000:.6f} 0.0\n" for i in range(150_000)),
        "MANY_SIMPACK": lambda: reference_text(S1002_FILE).replace(
            "    point.begin\n", "    point.begin\n" + "".join(f"{i * 1e-4:.4f} 0.0\n" for i in range(150_000))
        ),
        "MANY_SIMPACK_2": lambda: reference_text(S1002_FILE).replace(
            "    point.begin\n", "    point.begin\n" + "".join(f"{i * 1e-4:.4f} 0.0\n" for i in range(99_700))
        ),
        "SIMPACK_TXT": lambda: reference_text(S1002_FILE),
        "DUP": lambda: "".join(rows[:50] + [rows[49]] + rows[50:]),
    }
    data = special[content]() if isinstance(content, str) and content in special else content
    p = tmp_path / name
    (p.write_bytes if isinstance(data, bytes) else p.write_text)(data)
    import time

    t0 = time.perf_counter()
    if fragment is None:  # accepted: a SIMPACK file of any name, exact duplicate points dropped
        assert load_profile(str(p), "wheel").height_at(-0.055) == pytest.approx(0.028, abs=1e-6)
    else:
        msg = _error(p)
        assert fragment in msg, msg
    assert time.perf_counter() - t0 < 120.0  # a guard against a hang: parsing 100 000 points takes about 2 s


def test_missing_files_directories_and_devices_give_one_line(tmp_path):
    assert _error(tmp_path / "missing.prw").endswith("missing.prw: no such file")
    assert _error(tmp_path / "sub" / "missing.txt", "rail").endswith("missing.txt: no such file")
    d = tmp_path / "profiles.prw"
    d.mkdir()
    assert _error(d).endswith("profiles.prw: is a directory, not a profile file")
    if Path("/dev/null").exists():
        from railsim.contact.profile import ProfileError

        with pytest.raises(ProfileError, match=r"/dev/null: not a regular file"):
            load_profile("/dev/null", "rail")
    from railsim.contact.profile import ProfileError

    with pytest.raises(ProfileError, match="no such file"):
        read_yz(tmp_path / "nope.txt")
    with pytest.raises(ProfileError, match="is a directory"):
        read_simpack(d)
    # larger than any profile file: refused from its size, before reading (a sparse file)
    from railsim.contact.profile_io import MAX_FILE_BYTES

    big = tmp_path / "big.txt"
    with big.open("wb") as fh:
        fh.truncate(MAX_FILE_BYTES + 1)
    assert "big.txt: larger than 64 MiB, too large for a profile file" in _error(big)
    # an unknown name that is not a path still lists the valid names
    with pytest.raises(ProfileError, match=r"unknown rail profile 'UIC61': expected one of 60E1, UIC60"):
        load_profile("UIC61", "rail")


def test_generators_and_classes_refuse_implausible_sizes():
    from railsim.contact.profile import ProfileError

    with pytest.raises(ProfileError, match=r"s1002: 1e\+09 samples, expected 10 to 100000: use fewer samples"):
        s1002(n=10**9)
    with pytest.raises(ProfileError, match=r"rail_60e1: .* samples, expected 10 to 100000: use a larger spacing"):
        rail_60e1(spacing=1e-9)
    with pytest.raises(ProfileError, match="conical"):
        conical(0.1, n=10**9)
    s = np.linspace(-70.0, 60.0, 50)  # millimetres given as metres
    with pytest.raises(ProfileError, match=r"WheelProfile 'w': s reaches 70 m.*millimetres given as metres"):
        WheelProfile("w", s, np.zeros(50))
