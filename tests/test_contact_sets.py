"""Measured wheels that differ: a profile per side, a table per wheelset, contact sets from TOML."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import railsim
from railsim.contact.flanged_cone import flanged_cone
from railsim.contact.geometry import contact_geometry
from railsim.contact.standard_profiles import rail_60e1, s1002
from railsim.errors import InputError
from railsim.stability.equilibrium import equilibrium
from tests.cli_helpers import run_main
from tests.test_figure_rendering import check_figure

Y = np.linspace(-0.008, 0.008, 321)


def test_the_same_profiles_given_per_side_are_the_symmetric_geometry():
    wheel = s1002(0.43)
    g0 = contact_geometry(wheel, rail_60e1(), Y)
    g1 = contact_geometry(wheel, rail_60e1(), Y, left_wheel=dataclasses.replace(wheel), left_rail=rail_60e1())
    np.testing.assert_array_equal(g1.roll, g0.roll)
    np.testing.assert_array_equal(g1.delta_r, g0.delta_r)


@pytest.mark.parametrize("other", ["radius", "profile"])
def test_swapping_the_sides_mirrors_the_geometry(other):
    a = s1002(0.43)
    b = dataclasses.replace(a, nominal_radius=0.4305) if other == "radius" else flanged_cone(0.05)
    ab = contact_geometry(a, rail_60e1(), Y, left_wheel=b)
    ba = contact_geometry(b, rail_60e1(), Y, left_wheel=a)
    # the pair (right a, left b) at y is the pair (right b, left a) at -y seen from behind
    np.testing.assert_allclose(ab.right.radius, ba.left.radius[::-1], atol=1e-12)
    np.testing.assert_allclose(ab.right.angle, ba.left.angle[::-1], atol=1e-12)
    np.testing.assert_allclose(ab.roll, -ba.roll[::-1], atol=1e-12)
    k0 = Y.size // 2
    np.testing.assert_allclose(ab.height - ab.height[k0], ba.height[::-1] - ba.height[k0], atol=1e-12)


def test_a_larger_left_wheel_shifts_the_radius_difference():
    cone = flanged_cone(0.05)
    big = dataclasses.replace(cone, nominal_radius=cone.nominal_radius + 0.5e-3)
    y = np.linspace(-0.004, 0.004, 161)
    g = contact_geometry(cone, rail_60e1(), y, left_wheel=big)
    g0 = contact_geometry(cone, rail_60e1(), y)
    # Δr(0) = -0.5 mm plus what the roll (0.35 mrad, the larger wheel lifts its side) adds on the cones
    assert g.delta_r[80] == pytest.approx(-0.5e-3, abs=0.05e-3)
    assert g.roll[80] > 0  # left side up: the model's roll is + when the right side goes down
    assert np.polyfit(y, g.delta_r, 1)[0] == pytest.approx(np.polyfit(y, g0.delta_r, 1)[0], rel=1e-3)


# ---------------------------------------------------------------------------
# contact sets
# ---------------------------------------------------------------------------


@pytest.fixture()
def sets(tmp_path):
    files = {
        "left.toml": "[wheelset.w1]\nradius_left_mm = 430.5\n",
        "right.toml": "[wheelset.w1]\nradius_right_mm = 430.5\n",
        "mixed.toml": 'wheel = "S1002"\nrail = "60E1"\n[wheelset.w3]\ncontact = "flanged-cone:0.05/60E1"\n',
    }
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    return tmp_path


def test_each_wheelset_gets_its_own_table(sets):
    m = railsim.load_vehicle(aero="none", contact=str(sets / "mixed.toml"))
    t = m.contact_tables
    assert t["w1"] is t["w2"] is t["w4"] and t["w3"] is not t["w1"]
    assert t["w3"].description == "flanged-cone:0.05/60E1 1:40"
    assert m.contact_description == "mixed.toml: w1, w2, w4 S1002/60E1; w3 flanged-cone:0.05/60E1"
    # the compiled model reads the flanged cone under w3 only: its Δr slope 2λ = 0.1 at 1 mm
    x = np.zeros(len(m.state_names))
    names = m.state_names
    for w in ("w1", "w3"):
        x[names.index(f"y_{w}")] = 1e-3
    out = m.with_params(V=50.0).outputs(0.0, x)
    # a wheelset displaced 1 mm without yaw slips on each wheel by nu_x = (r_0 - r)/r_0, r from its own table
    r0 = m.params["r_0"]
    for w, i in (("w1", 1), ("w3", 3)):
        r_right = np.interp(1e-3, t[w].y, t[w].channels["r_R"])
        assert out[f"nux_R{i}"] == pytest.approx((r0 - r_right) / r0, rel=0.02), w
    assert out["nux_R3"] != pytest.approx(out["nux_R1"], rel=0.1)
    tables = m.cubic_tables()
    assert len(tables) == 6  # contact1..contact4, track, wind
    assert not np.array_equal(tables[0][2], tables[2][2]) and np.array_equal(tables[0][2], tables[1][2])


def test_a_radius_difference_steers_the_wheelset_and_mirrors(sets):
    eq = {}
    for side in ("left", "right"):
        m = railsim.load_vehicle(aero="none", contact=str(sets / f"{side}.toml")).with_params(V=200 / 3.6)
        x = equilibrium(m)
        eq[side] = {k: float(x[m.state_names.index(k)]) for k in ("y_w1", "psi_w1", "y_w2", "y_c")}
    # a larger left wheel: the wheelset runs to the right until the right radius catches up (0.45 mm here)
    assert 0.2e-3 < eq["left"]["y_w1"] < 0.5e-3
    # mirrored to 1e-4: the radii are centred on r_0, so the larger wheel is r_0 + 0.25 mm in one case and
    # the smaller r_0 - 0.25 mm in the other (the curvatures and ellipses differ by that much)
    for k, v in eq["left"].items():
        assert eq["right"][k] == pytest.approx(-v, rel=1e-4), k
    assert abs(eq["left"]["y_w2"]) < abs(eq["left"]["y_w1"])


BAD_SETS = {
    "[wheelset.w9]\nwheel = 'S1002'\n": r"no wheelset .w9. \(its wheelsets: w1, w2, w3, w4\)",
    "[wheelset.w1]\nwhell = 'S1002'\n": r"\[wheelset\.w1\]: unknown field 'whell'",
    "[wheelset.w1]\ncontact = 'conical:0.05'\nwheel = 'S1002'\n": r"give either 'contact' or the profiles",
    "[wheelset.w1]\nradius_left_mm = 0.43\n": r"field 'radius_left_mm': 0.43 mm is not a wheel radius",
    "wheel = 'S1002'\nwheel_left = 'S1002'\n": r"field 'wheel': give 'wheel' or 'wheel_left'/'wheel_right', not both",
    "wheel = [1\n": r"not valid TOML",
}


@pytest.mark.parametrize("text", sorted(BAD_SETS))
def test_bad_contact_sets_are_one_line_naming_file_and_field(tmp_path, text):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(InputError, match=BAD_SETS[text]) as info:
        railsim.load_vehicle(aero="none", contact=str(path))
    assert "\n" not in str(info.value) and str(info.value).startswith(str(path))


def test_profile_files_are_found_beside_the_toml(tmp_path, capsys):
    import math

    from railsim.contact.standard_profiles import s1002 as make

    w = make(0.43)
    s = np.linspace(w.s[0], w.s[-1], 2601)
    (tmp_path / "w1_left.txt").write_text("\n".join(f"{1e3 * a:.6f} {1e3 * b:.6f}" for a, b in zip(s, w.height_at(s))))
    (tmp_path / "set.toml").write_text('[wheelset.w1]\nwheel_left = "w1_left.txt"\n')
    rc, out, err = run_main(
        capsys,
        "simulate",
        "--speed",
        "200",
        "--aero",
        "none",
        "--t-end",
        "0.2",
        "--contact",
        str(tmp_path / "set.toml"),
        "--json",
    )
    assert rc == 0, err
    data = json.loads(out)
    assert data["contact"] == "set.toml: w1 S1002|w1_left.txt/60E1; w2, w3, w4 S1002/60E1"
    assert math.isfinite(data["max_abs"]["y_w1"]) if "max_abs" in data else True


def test_contact_command_takes_a_left_wheel_and_draws_the_pair(tmp_path, capsys):
    rc, out, err = run_main(
        capsys, "contact", "--wheel-left", "flanged-cone:0.05", "--json", "--plot", str(tmp_path / "c.png")
    )
    assert rc == 0, err
    data = json.loads(out)
    assert data["pair"] == "S1002|flanged-cone:0.05/60E1 1:40"
    y = np.array(data["y"])
    k0 = int(np.argmin(np.abs(y)))
    assert abs(data["delta_r"][k0]) > 1e-5  # no longer zero at the centre
    assert data["rolling_radius_left"] != data["rolling_radius_right"][::-1]


def test_contact_figure_passes_the_figure_checks():
    from railsim.contact.pair import profile_pair
    from railsim.contact.sections import wheelset_sections
    from railsim.plots.contact import contact_overview_figure

    pair = profile_pair()
    sections = wheelset_sections(s1002(0.43), rail_60e1(), [0.0, 0.003, 0.006, 0.009])
    fig = contact_overview_figure(pair.geometry, pair.conicity, sections)
    fig.canvas.draw()
    check_figure(fig)
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_placed_wheels_touch_their_rails_at_the_contact_points():
    from railsim.contact.sections import wheelset_sections

    for sec in wheelset_sections(s1002(0.43), rail_60e1(), [0.0, 0.003, 0.006, 0.009]):
        wy, wz = sec.wheel_right
        ry, rz = sec.rail_right
        lo, hi = max(wy.min(), ry.min()), min(wy.max(), ry.max())
        grid = np.linspace(lo, hi, 20001)
        gap = np.interp(grid, wy, wz) if np.all(np.diff(wy) > 0) else None
        if gap is None:  # the rolled flange may fold back: compare on the wheel's own points
            gap_pts = wz - np.interp(wy, ry, rz, left=-1, right=-1)
            assert gap_pts[(wy > lo) & (wy < hi)].min() > -2e-5, sec.y
        else:
            g = gap - np.interp(grid, ry, rz)
            assert g.min() > -2e-5 and g.min() < 2e-5, sec.y  # touches, does not sink in (20 um of sampling)
        cy, cz = sec.contact_right
        assert np.min(np.hypot(wy - cy, wz - cz)) < 2e-4  # the contact point is on the placed wheel


def test_a_study_names_its_contact_files_relative_to_itself(tmp_path, monkeypatch):
    from railsim.studies.spec import load_study

    folder = tmp_path / "study"
    folder.mkdir()
    (folder / "wheels.toml").write_text("[wheelset.w1]\nradius_left_mm = 430.5\n")
    text = (
        '[study]\ndesign = "full"\nresponse = "linear_critical_speed"\naero = "steady"\ncontact = "{}"\n'
        '[[factor]]\nparam = "K_py"\nlevels = [6.0e6, 9.0e6]\n'
    )
    (folder / "s.toml").write_text(text.format("wheels.toml"))
    monkeypatch.chdir(tmp_path)  # not the study's folder
    spec = load_study(folder / "s.toml")
    assert spec.contact == str((folder / "wheels.toml").resolve())
    (folder / "s2.toml").write_text(text.format("S1002/60E1"))
    assert load_study(folder / "s2.toml").contact == "S1002/60E1"  # names stay names


def test_contact_command_lists_a_contact_set(sets, capsys):
    rc, out, err = run_main(capsys, "contact", "--contact", str(sets / "mixed.toml"), "--json")
    assert rc == 0, err
    data = json.loads(out)
    rows = {tuple(r["wheelsets"]): r for r in data["wheelsets"]}
    assert set(rows) == {("w1", "w2", "w4"), ("w3",)}
    # the flanged cone's tread: 0.05 at every amplitude up to the flange, S1002/60E1 its 0.183 at 3 mm
    assert rows[("w3",)]["equivalent_conicity"]["3"] == pytest.approx(0.05, abs=0.005)
    assert rows[("w1", "w2", "w4")]["equivalent_conicity"]["3"] == pytest.approx(0.1835, abs=2e-3)
