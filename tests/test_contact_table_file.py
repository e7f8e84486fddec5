"""Contact functions tabulated by another tool (``--contact table:FILE``): reading, derived channels, checks."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from railsim.contact.geometry import contact_geometry
from railsim.contact.pair import profile_pair
from railsim.contact.standard_profiles import rail_60e1, s1002
from railsim.contact.table_file import ContactTableError, read_contact_table, roll_and_height
from tests.cli_helpers import run_main

DYTSI = "RSGEO_S1002_UIC60_1in40.dat"


@pytest.fixture(scope="module")
def dytsi_path(reference_dir):
    return reference_dir / "profiles" / DYTSI


def _write_pair_csv(path, pair, *, units=("mm", "deg", "mm"), drop=(), extra_comment=""):
    """The runtime channels of a profile pair's table as a CSV in the given (length, angle, semi-axis) units."""
    t = pair.table
    lu, au, su = units
    lf = {"mm": 1e3, "m": 1.0}[lu]
    af = {"deg": 180 / math.pi, "rad": 1.0}[au]
    sf = {"mm": 1e3, "m": 1.0}[su]
    cols = {
        f"y [{lu}]": t.y * lf,
        f"r_L [{lu}]": t.channels["r_L"] * lf,
        f"r_R [{lu}]": t.channels["r_R"] * lf,
        f"delta_L [{au}]": t.channels["delta_L"] * af,
        f"delta_R [{au}]": t.channels["delta_R"] * af,
        "phi_w [rad]": t.channels["phi_w"],
        f"z_w [{lu}]": t.channels["z_w"] * lf,
        f"a_L [{su}]": t.channels["a_L"] * sf,
        f"b_L [{su}]": t.channels["b_L"] * sf,
        f"a_R [{su}]": t.channels["a_R"] * sf,
        f"b_R [{su}]": t.channels["b_R"] * sf,
    }
    cols = {k: v for k, v in cols.items() if k.split()[0] not in drop}
    lines = [f"# exported contact functions{extra_comment}", ", ".join(cols)]
    data = np.column_stack(list(cols.values()))
    lines += [", ".join(f"{v:.17g}" for v in row) for row in data]
    path.write_text("\n".join(lines) + "\n")
    return path


# ---------------------------------------------------------------------------
# the DYTSI/RSGEO layout
# ---------------------------------------------------------------------------


def test_dytsi_table_is_mirrored_and_keeps_the_radius_difference(dytsi_path):
    raw = np.loadtxt(dytsi_path, skiprows=2)
    c = read_contact_table(dytsi_path, nominal_radius=0.425, half_gauge=0.75, normal_load=66_000.0)
    assert c.layout == "dytsi" and c.symmetric
    assert c.y[0] == pytest.approx(-0.017) and c.y[-1] == pytest.approx(0.017) and c.y.size == 3401
    np.testing.assert_array_equal(c.left["r"], c.right["r"][::-1])  # left(y) = right(-y)
    np.testing.assert_array_equal(c.left["delta"], c.right["delta"][::-1])
    k = np.searchsorted(raw[:, 0], -0.017 - 1e-9)
    right = raw[k : k + 3401]
    np.testing.assert_allclose(c.delta_r, right[:, 6] - right[::-1, 6], atol=1e-15)  # the file's Δr, unshifted
    np.testing.assert_allclose(c.right["delta"], right[:, 2], atol=0)
    # the semi-axes scaled from the file's normal force to the reference load as N^(1/3)
    np.testing.assert_allclose(c.right["a"], right[:, 3] * np.cbrt(66_000.0 / right[:, 1]), rtol=1e-12)
    k0 = int(np.argmin(np.abs(c.y)))
    assert 0.5 * (c.left["r"][k0] + c.right["r"][k0]) == pytest.approx(0.425, abs=1e-12)
    assert c.half_spacing == pytest.approx(0.7563, abs=1e-4)
    assert "roll and height (rigid contact)" in c.derived and any("C33" in d for d in c.derived)


def test_dytsi_kalker_coefficients_agree_with_ours(dytsi_path):
    from railsim.contact.kalker import kalker_coefficients

    c = read_contact_table(dytsi_path, nominal_radius=0.425)
    tread = np.abs(c.y) < 4e-3
    c11, c22, c23, _ = kalker_coefficients(c.right["a"][tread] / c.right["b"][tread], 0.3)
    # DYTSI's own C11, C22 against Kalker's table at the same ellipse ratio: a few per cent (its nu is not stated)
    np.testing.assert_allclose(c.right["C11"][tread], c11, rtol=0.05)
    np.testing.assert_allclose(c.right["C22"][tread], c22, rtol=0.05)


def test_a_radius_far_from_r0_is_shifted_with_a_note(dytsi_path):
    from railsim.contact.table_file import ContactTableNotice

    with pytest.warns(ContactTableNotice, match=r"424\.88 mm is not r_0 = 430\.00 mm.*\+5\.12 mm"):
        c = read_contact_table(dytsi_path, nominal_radius=0.43)
    assert c.radius_shift == pytest.approx(0.43 - 0.4248830, abs=1e-6)


# ---------------------------------------------------------------------------
# the roll and height from the rigid-contact constraint
# ---------------------------------------------------------------------------


def test_roll_and_height_from_angles_match_the_full_contact_geometry():
    y = np.linspace(-0.008, 0.008, 1601)
    g = contact_geometry(s1002(0.43), rail_60e1(), y)
    arm_r, arm_l = g.right.Y - g.y, -(g.left.Y - g.y)
    roll, height = roll_and_height(g.y, g.left.angle, g.right.angle, g.left.radius, g.right.radius, arm_l, arm_r)
    tread = np.abs(y) <= 0.005
    # on the tread: the integral of the constraint is the solver's roll to 1 % of its range
    assert np.max(np.abs(roll - g.roll)[tread]) < 0.01 * np.max(np.abs(g.roll[tread]))
    assert np.max(np.abs(height - g.height)[tread]) < 0.01 * np.max(np.abs(g.height[tread]))
    # on the flange (to 7.5 mm, 7 mrad of roll): within 3 %
    flange = np.abs(y) <= 0.0075
    assert np.max(np.abs(roll - g.roll)[flange]) < 0.03 * np.max(np.abs(g.roll[flange]))


def test_roll_of_conical_wheels_on_knife_edge_rails_is_the_closed_form():
    lam, r0, a0 = 0.05, 0.43, 0.75
    y = np.linspace(-0.005, 0.005, 1001)
    gamma = np.full_like(y, math.atan(lam))
    roll, height = roll_and_height(
        y, gamma, gamma, r0 - lam * y, r0 + lam * y, np.full_like(y, a0), np.full_like(y, a0)
    )
    # theta' = (2 lam)/(2 a0 - 2 r0 lam) at the centre: the right side rises (model roll negative)
    k0 = 500
    slope = -(roll[k0 + 1] - roll[k0 - 1]) / (y[k0 + 1] - y[k0 - 1])
    assert slope == pytest.approx(lam / (a0 - r0 * lam), rel=1e-4)
    # the axle rises to second order: dz/dy = theta (1 + lam^2)(1 + r0 theta')
    rate = lam / (a0 - r0 * lam)
    lift = 0.5 * rate * (1 + lam**2) * (1 + r0 * rate) * y[-1] ** 2
    assert -height[-1] == pytest.approx(lift, rel=0.01)


# ---------------------------------------------------------------------------
# CSV with named columns and units
# ---------------------------------------------------------------------------


def test_csv_of_a_profile_pair_reproduces_its_table(tmp_path):
    pair = profile_pair()
    path = _write_pair_csv(tmp_path / "pair.csv", pair)
    c = read_contact_table(path, nominal_radius=0.43)
    t, ref = c.table(), pair.table
    np.testing.assert_allclose(t.y, ref.y, atol=1e-15)
    for ch in ("r_L", "r_R", "delta_L", "delta_R", "phi_w", "z_w", "a_L", "b_R"):
        np.testing.assert_allclose(t.channels[ch], ref.channels[ch], rtol=1e-12, atol=1e-15, err_msg=ch)
    for ch in ("C11_L", "C22_R", "C23_R", "C33_L"):
        np.testing.assert_allclose(t.channels[ch], ref.channels[ch], rtol=1e-9, err_msg=ch)
    assert c.conicity()[0.003] == pytest.approx(pair.conicity[0.003], abs=5e-3)


def test_vehicle_on_the_csv_table_has_the_profile_pairs_right_hand_side(tmp_path):
    import railsim

    path = _write_pair_csv(tmp_path / "pair.csv", profile_pair())
    ref = railsim.load_vehicle(aero="steady")
    tab = railsim.load_vehicle(aero="steady", contact=f"table:{path}")
    assert tab.contact_table.description == "table:pair.csv"
    rng = np.random.default_rng(7)
    x = np.zeros(len(ref.state_names))
    for i, name in enumerate(ref.state_names):
        if name.startswith("y_w"):
            x[i] = rng.uniform(-4e-3, 4e-3)
        elif name.startswith("dy_w") or name.startswith("psi_w"):
            x[i] = rng.uniform(-1e-3, 1e-3)
    p = {"V": 300 / 3.6}
    np.testing.assert_allclose(tab.rhs(0.0, x, p), ref.rhs(0.0, x, p), rtol=1e-8, atol=1e-9)
    assert np.max(np.abs(ref.rhs(0.0, x, p))) > 1.0  # a state that loads the contacts


def test_csv_roll_is_derived_when_not_given(tmp_path):
    pair = profile_pair()
    path = _write_pair_csv(tmp_path / "noroll.csv", pair, drop=("phi_w", "z_w"))
    c = read_contact_table(path)
    assert "roll and height (rigid contact)" in c.derived
    tread = np.abs(c.y) <= 0.004
    ref = pair.table.channels["phi_w"]
    # the arms default to a_0 (the CSV has no contact positions): a few per cent on the tread
    assert np.max(np.abs(c.roll - ref)[tread]) < 0.05 * np.max(np.abs(ref[tread]))


def test_one_wheel_csv_is_mirrored_and_curvature_sums_give_hertz_axes(tmp_path):
    from railsim.contact.hertz import hertz_semi_axes

    y = np.linspace(-10, 10, 201)  # mm
    r = 430.0 + 0.1 * y + 0.004 * y**2  # mm
    lines = ["y [mm], r [mm], delta [deg], A [1/m], B [1/m]"]
    lines += [f"{a:.6f}, {b:.9f}, {math.degrees(math.atan(0.1 + 0.008 * a)):.9f}, 1.1628, 2.5" for a, b in zip(y, r)]
    path = tmp_path / "one.csv"
    path.write_text("\n".join(lines) + "\n")
    c = read_contact_table(path, nominal_radius=0.43, normal_load=60_000.0)
    np.testing.assert_allclose(c.left["r"], c.right["r"][::-1], atol=1e-15)
    np.testing.assert_allclose(c.delta_r, 2 * 0.1 * c.y, atol=1e-12)
    a, b = hertz_semi_axes(60_000.0, 1.1628, 2.5)
    np.testing.assert_allclose(c.right["a"], a, rtol=1e-12)
    np.testing.assert_allclose(c.left["b"], b, rtol=1e-12)


def test_declared_asymmetric_pair_is_accepted(tmp_path):
    pair = profile_pair()
    path = tmp_path / "asym.csv"
    _write_pair_csv(path, pair)
    text = path.read_text().splitlines()
    # a worn right wheel: 0.2 mm more rolling radius everywhere on the right
    header = text[1].split(", ")
    j = header.index("r_R [mm]")
    rows = []
    for line in text[2:]:
        v = line.split(", ")
        v[j] = f"{float(v[j]) + 0.2:.17g}"
        rows.append(", ".join(v))
    path.write_text("\n".join([text[0], text[1], *rows]) + "\n")
    with pytest.raises(ContactTableError, match=r"not mirror images .*declare it with a comment line '# asymmetric'"):
        read_contact_table(path)
    path.write_text("\n".join(["# asymmetric", text[1], *rows]) + "\n")
    c = read_contact_table(path)
    assert not c.symmetric
    k0 = int(np.argmin(np.abs(c.y)))
    assert c.delta_r[k0] == pytest.approx(0.2e-3, abs=1e-9)


# ---------------------------------------------------------------------------
# one line naming the file and the column
# ---------------------------------------------------------------------------

BAD_TABLES = {
    "no unit": (
        "y, r [mm], delta [rad], a [mm], b [mm]",
        r"column 'y' has no unit: write it in brackets, e\.g\. 'y \[m\]'",
    ),
    "unknown column": (
        "y [mm], r [mm], delta [rad], a [mm], b [mm], wear [mm]",
        r"column 'wear' is not a contact function",
    ),
    "wrong unit": ("y [mm], r [mm], delta [kg], a [mm], b [mm]", r"column 'delta': unit 'kg' is not a angle unit"),
    "radius in m read as mm": (
        "y [mm], r [m], delta [rad], a [mm], b [mm]",
        r"column 'r' at y = .* outside the physical range",
    ),
    "no ellipse": ("y [mm], r [mm], delta [rad]", r"no contact ellipse: give the semi-axes 'a' and 'b'"),
    "mixed": ("y [mm], r [mm], delta_L [rad], delta_R [rad], a [mm], b [mm]", r"mixes one-wheel columns"),
}


@pytest.mark.parametrize("case", sorted(BAD_TABLES))
def test_bad_tables_are_one_line_naming_file_and_column(tmp_path, case):
    header, pattern = BAD_TABLES[case]
    n = len(header.split(","))
    y = np.linspace(-8, 8, 33)
    base = {
        "y": y,
        "r": 430 + 0.1 * y,
        "delta": np.full_like(y, 0.03),
        "a": np.full_like(y, 6.0),
        "b": np.full_like(y, 4.0),
    }
    rows = []
    for yy, k in zip(y, range(y.size)):
        vals = [base["y"][k], base["r"][k], base["delta"][k], base["a"][k], base["b"][k], 0.03][:n]
        if case == "mixed":
            vals = [yy, base["r"][k], 0.03, 0.03, 6.0, 4.0]
        rows.append(", ".join(f"{v:.9g}" for v in vals))
    path = tmp_path / f"{case.replace(' ', '_')}.csv"
    path.write_text("\n".join([header, *rows]) + "\n")
    with pytest.raises(ContactTableError, match=pattern) as info:
        read_contact_table(path)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(str(path))


def test_y_must_increase_and_reach_the_centre(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("y [mm], r [mm], delta [rad], a [mm], b [mm]\n0, 430, 0.03, 6, 4\n-1, 430, 0.03, 6, 4\n")
    with pytest.raises(ContactTableError, match=r"column 'y' must increase from row to row: -1 mm follows 0 mm"):
        read_contact_table(path)
    rows = [f"{v:g}, {430 + 0.1 * v:g}, 0.03, 6, 4" for v in np.linspace(1, 9, 9)]
    path.write_text("y [mm], r [mm], delta [rad], a [mm], b [mm]\n" + "\n".join(rows) + "\n")
    with pytest.raises(ContactTableError, match=r"must reach at least 2 mm on either side of the centred position"):
        read_contact_table(path)


def test_roll_of_the_wrong_sign_is_refused(tmp_path):
    pair = profile_pair()
    path = _write_pair_csv(tmp_path / "sign.csv", pair)
    text = path.read_text().splitlines()
    j = text[1].split(", ").index("phi_w [rad]")
    rows = []
    for line in text[2:]:
        v = line.split(", ")
        v[j] = f"{-float(v[j]):.17g}"
        rows.append(", ".join(v))
    path.write_text("\n".join([text[0], text[1], *rows]) + "\n")
    with pytest.raises(ContactTableError, match=r"column 'phi_w' has the sign .* negate the column"):
        read_contact_table(path)


def test_left_wheel_table_is_refused_with_the_fix(tmp_path):
    y = np.linspace(-8, 8, 33)
    rows = [f"{v:g}, {430 - 0.1 * v:.6f}, 0.03, 6, 4" for v in y]
    path = tmp_path / "left.csv"
    path.write_text("y [mm], r [mm], delta [rad], a [mm], b [mm]\n" + "\n".join(rows) + "\n")
    with pytest.raises(ContactTableError, match=r"falls as the wheelset moves right.*negate the y column"):
        read_contact_table(path)


# ---------------------------------------------------------------------------
# the command line
# ---------------------------------------------------------------------------


def test_contact_command_reads_a_table(dytsi_path, tmp_path, capsys):
    rc, out, err = run_main(
        capsys, "contact", "--contact", f"table:{dytsi_path}", "--json", "--plot", str(tmp_path / "c.png")
    )
    assert rc == 0, err
    data = json.loads(out)
    assert data["pair"] == f"table:{DYTSI}" and data["layout"] == "dytsi" and data["symmetric"]
    assert len(data["y"]) == 3401
    # the DYTSI pair's flange is farther out than our S1002/60E1's (contact angle > 0.9 rad only past 8 mm)
    y, ang = np.array(data["y"]), np.array(data["contact_angle_right"])
    assert y[np.argmax(ang > 0.9)] > 0.008
    assert 0.02 < data["equivalent_conicity"]["3"] < 0.1
    assert (tmp_path / "c.png").stat().st_size > 10_000
    assert "424.88 mm is not r_0" in err


def test_missing_table_file_is_one_line(tmp_path, capsys):
    missing = tmp_path / "none.csv"
    rc, out, err = run_main(
        capsys, "simulate", "--speed", "200", "--aero", "none", "--t-end", "0.1", "--contact", f"table:{missing}"
    )
    assert rc != 0 and out == ""
    assert "none.csv" in err and len(err.strip().splitlines()) == 1, err


def test_simulate_on_a_tabulated_contact(dytsi_path, capsys):
    rc, out, err = run_main(
        capsys,
        "simulate",
        "--speed",
        "300",
        "--aero",
        "steady",
        "--t-end",
        "1",
        "--contact",
        f"table:{dytsi_path}",
        "--json",
    )
    assert rc == 0, err
    assert json.loads(out)["contact"] == f"table:{DYTSI}"


# ---------------------------------------------------------------------------
# hostile files: every failure is the one-line error, never a traceback
# ---------------------------------------------------------------------------

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_TOKENS = st.sampled_from(
    [
        "y [mm]",
        "r [mm]",
        "delta [rad]",
        "a [mm]",
        "b [mm]",
        "r_L [m]",
        "phi_w [rad]",
        "nan",
        "1e400",
        "-3",
        "0",
        "430",
        "0.03",
        "6",
        "# asymmetric",
        "# normal_load = x",
        '"rh(51)"',
        "",
        ",",
        ";",
        "\t",
        "[",
        "]",
        "x",
    ]
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(lines=st.lists(st.lists(_TOKENS, max_size=8).map(" ".join), max_size=12))
def test_random_tables_fail_in_one_line(tmp_path, lines):
    path = tmp_path / "h.csv"
    path.write_text("\n".join(lines) + "\n")
    try:
        read_contact_table(path)
    except ContactTableError as exc:
        assert "\n" not in str(exc) and str(exc).startswith(str(path))


_HEADERS = st.sampled_from(
    [
        "y [mm], r [mm], delta [rad], a [mm], b [mm]",
        "y [mm], r_L [mm], r_R [mm], delta_L [rad], delta_R [rad], a_L [mm], b_L [mm], a_R [mm], b_R [mm]",
        "y [m], dr [m], delta [deg], A [1/m], B [1/m]",
        "y [mm], r [mm], delta [rad], a [mm], b [mm], phi_w [rad], N [kN]",
    ]
)
_VALUES = st.floats(allow_nan=True, allow_infinity=True) | st.floats(min_value=-20, max_value=20)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(header=_HEADERS, data=st.data())
def test_random_numbers_under_a_valid_header_fail_in_one_line(tmp_path, header, data):
    n = len(header.split(","))
    rows = data.draw(st.lists(st.lists(_VALUES, min_size=n, max_size=n), max_size=30))
    increasing = data.draw(st.booleans())
    if increasing and rows:  # a column y that increases through 0, so that the checks behind it are reached
        ys = np.linspace(-8.0, 8.0, len(rows))
        rows = [[y, *r[1:]] for y, r in zip(ys, rows)]
    path = tmp_path / "v.csv"
    path.write_text(header + "\n" + "\n".join(", ".join(repr(v) for v in r) for r in rows) + "\n")
    try:
        c = read_contact_table(path)
    except ContactTableError as exc:
        assert "\n" not in str(exc) and str(exc).startswith(str(path))
    else:  # what was accepted is a usable table
        assert np.all(np.isfinite(c.table().cubic_coefficients()))
