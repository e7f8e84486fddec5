"""Contact geometry from profiles: exact cases, symmetry, the DYTSI table, conicity, speed of the tables."""

from __future__ import annotations

import os

import numpy as np
import pytest
from scipy.optimize import fsolve

from railsim.contact.conicity import equivalent_conicity
from railsim.contact.geometry import Track, contact_geometry, geometry_table
from railsim.contact.pair import profile_pair
from railsim.contact.profile import RailProfile
from railsim.contact.standard_profiles import conical, rail_60e1, s1002

Y5 = np.linspace(-0.005, 0.005, 1001)


@pytest.fixture(scope="module")
def s1002_60e1():
    return contact_geometry(s1002(0.46), rail_60e1(), np.linspace(-0.01, 0.01, 2001))


@pytest.mark.parametrize("lam", [0.05, 0.2])
def test_cone_on_any_rail_without_roll_coupling_gives_two_lambda_y(lam):
    g = contact_geometry(conical(lam, 0.46), rail_60e1(), Y5, roll_coupling=False)
    np.testing.assert_allclose(g.delta_r, 2 * lam * Y5, rtol=0, atol=1e-9)
    for amp in (0.001, 0.003):
        assert equivalent_conicity(Y5, g.delta_r, amp, 0.46, 0.75) == pytest.approx(lam, rel=1e-6)


def crowned_rail(radius: float = 0.3, crown: float = 0.025, flank: float = 3.0) -> RailProfile:
    """A circular crown of ``radius`` over |u| <= crown with straight flanks of slope ``flank``."""
    u = np.linspace(-0.032, 0.032, 6401)
    au = np.abs(u)
    h = radius - np.sqrt(radius**2 - np.minimum(au, crown) ** 2)
    h = -(h + flank * np.maximum(au - crown, 0.0))
    return RailProfile("crown", u, h)


def cone_on_circle(lam, r0, tape, centre_y, radius, y):
    """Closed form: both cone generators tangent to their rail circles; returns (Δr, roll, axle height)."""
    n0 = np.hypot(lam, 1.0)

    def lines(phi, z):
        c, s = np.cos(phi), np.sin(phi)
        rot = lambda v: np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])  # noqa: E731
        out = []
        for side in (+1, -1):  # right, left
            x0 = np.array([y, z]) + rot(np.array([side * tape, -r0]))
            n = rot(np.array([side * lam, -1.0]) / n0)  # normal towards the rail
            centre = np.array([side * centre_y, -radius])
            out.append((x0, n, centre))
        return out

    def eqs(v):
        phi, z = v
        return [n @ (centre - x0) - radius for x0, n, centre in lines(phi, z)]

    phi, z = fsolve(eqs, [lam * y / tape, r0], xtol=1e-13)
    radii = []
    for side, (_, n, centre) in zip((+1, -1), lines(phi, z), strict=True):
        p = centre - radius * n
        c, s = np.cos(phi), np.sin(phi)
        d = p - np.array([y, z])
        yw = c * d[0] + s * d[1]  # axial coordinate in the wheelset frame
        radii.append(r0 - lam * (side * yw - tape))
    return radii[0] - radii[1], phi, z


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # fsolve at its last digits
def test_cone_with_roll_matches_the_closed_form_tangency_solution():
    lam, r0, track = 0.05, 0.46, Track(inclination=0.0)
    rail = crowned_rail()
    g = contact_geometry(conical(lam, r0), rail, Y5, track=track)
    # where the crown top sits: the gauge point 14 mm below it is at gauge/2
    depth_crown = 0.3 - np.sqrt(0.3**2 - 0.025**2)
    centre_y = track.gauge / 2 + 0.025 + (0.014 - depth_crown) / 3.0
    tape = track.flange_back_spacing / 2 + 0.070
    for k in range(0, Y5.size, 100):
        dr, phi, _ = cone_on_circle(lam, r0, tape, centre_y, 0.3, Y5[k])
        assert g.delta_r[k] == pytest.approx(dr, abs=1e-9), Y5[k]
        assert g.roll[k] == pytest.approx(-phi, abs=1e-10)  # model convention: right side down is positive
    # the roll coupling is real geometry: Δr exceeds 2λy by the axial contact shift
    k = Y5.size - 1
    assert g.delta_r[k] > 2 * lam * Y5[k] * 1.01


def test_symmetric_profiles_give_symmetric_geometry(s1002_60e1):
    g = s1002_60e1
    np.testing.assert_allclose(g.delta_r, -g.delta_r[::-1], atol=1e-12)
    np.testing.assert_allclose(g.left.angle, g.right.angle[::-1], atol=1e-12)
    np.testing.assert_allclose(g.roll, -g.roll[::-1], atol=1e-14)
    np.testing.assert_allclose(g.height, g.height[::-1], atol=1e-14)
    np.testing.assert_allclose(g.a_left, g.a_right[::-1], rtol=1e-9)


def test_s1002_60e1_flange_contact_is_a_resolved_jump(s1002_60e1):
    g = s1002_60e1
    jumps = g.jumps()["right"]
    assert np.any((jumps > 0.004) & (jumps < 0.008))  # onto the flange root and the flange
    k = np.argmin(np.abs(g.y - 0.009))
    assert g.right.angle[k] > 0.6  # flange contact: tens of degrees
    for jump in jumps[jumps > 0][:2]:  # the tread jump near the centre and the jump to the flange root
        j = np.argmin(np.abs(g.y - jump))
        # on either side of the jump the other contact point almost touches: a second contact point
        assert np.min(g.right.second_gap[j - 2 : j + 3]) < 1e-5
        assert abs(g.right.second_Y[j + 1] - g.right.Y[j]) < 1e-3  # it is where the contact was


def test_agreement_with_the_dytsi_table_in_magnitude(reference_dir):
    ref = np.loadtxt(reference_dir / "profiles" / "RSGEO_S1002_UIC60_1in40.dat", skiprows=2)
    y = np.linspace(-0.004, 0.0, 401)
    g = contact_geometry(s1002(0.425), rail_60e1(), y, normal_load=66660.0)
    for yy in (-0.003, -0.002, -0.001):
        k = np.argmin(np.abs(ref[:, 0] - yy))
        j = np.argmin(np.abs(y - yy))
        assert abs(g.right.angle[j] - ref[k, 2]) < 0.006  # rad
        assert abs(g.right.radius[j] - ref[k, 6]) < 0.06e-3  # m
        assert g.a_right[j] == pytest.approx(ref[k, 3], rel=0.12)
        assert g.b_right[j] == pytest.approx(ref[k, 4], rel=0.25)


def test_manchester_pair_conicity_is_low_and_plausible():
    g = contact_geometry(s1002(0.46), rail_60e1(), np.linspace(-0.01, 0.01, 2001))
    tan_gamma = equivalent_conicity(g.y, g.delta_r, 0.003, 0.46, g.contact_spacing)
    # measured 0.1836; the same pair at r0 = 0.43 m (the vehicle's table) gives 0.1835, the README's 0.18: the
    # nominal radius hardly changes delta r(y).  2e-3 is about 0.1 mm of gauge (1 mm moves it by 0.016).
    assert tan_gamma == pytest.approx(0.1836, abs=2e-3)
    assert tan_gamma == pytest.approx(profile_pair().conicity[0.003], abs=1e-3)


def test_vehicle_table_is_centred_and_flange_limited():
    pair = profile_pair()
    t = pair.table
    k0 = np.argmin(np.abs(t.y))
    assert t.channels["r_L"][k0] == pytest.approx(0.43, abs=1e-12)  # pure rolling at the centre
    assert t.channels["phi_w"][k0] == 0.0 and t.channels["z_w"][k0] == 0.0
    # the README's 0.37 / 0.23 / 0.18 / 0.16 at 1-4 mm, measured 0.3707 / 0.2293 / 0.1835 / 0.1648; 2e-3 is
    # about 0.1 mm of gauge (1 mm moves the 3 mm value by 0.016)
    for amplitude, value in {0.001: 0.3707, 0.002: 0.2293, 0.003: 0.1835, 0.004: 0.1648}.items():
        assert pair.conicity[amplitude] == pytest.approx(value, abs=2e-3), amplitude
    coef = t.cubic_coefficients()
    assert np.all(np.isfinite(coef))


def test_geometry_table_channels_follow_model_conventions(s1002_60e1):
    t = geometry_table(s1002_60e1)
    k = np.argmin(np.abs(t.y - 0.003))
    assert t.channels["phi_w"][k] < 0  # right wheel climbs: right side rises, roll (z down) negative
    assert t.channels["z_w"][k] < 0  # the axle rises
    assert t.channels["r_R"][k] > t.channels["r_L"][k]


# ---------------------------------------------------------------------------
# Pairs without a contact geometry: one line naming the pair (ContactGeometryError)
# ---------------------------------------------------------------------------


def _geometry_error(call) -> str:
    """The one-line ContactGeometryError message of ``call()`` (raised without any warning)."""
    import warnings

    from railsim.contact.geometry import ContactGeometryError

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ContactGeometryError) as info:
            call()
    msg = str(info.value)
    assert "\n" not in msg, msg
    return msg


def test_contact_geometry_error_is_an_input_error():
    from railsim.contact.geometry import ContactGeometryError
    from railsim.errors import InputError

    assert issubclass(ContactGeometryError, InputError) and issubclass(ContactGeometryError, ValueError)


def test_roll_that_does_not_converge_names_the_pair_and_the_displacements():
    # a rail with 0.05 mm of noise, built directly (the file readers refuse such profiles up front)
    r = rail_60e1()
    noisy = RailProfile("noisy", r.u, r.height + np.random.default_rng(1).normal(0.0, 0.05e-3, r.u.size))
    msg = _geometry_error(lambda: contact_geometry(s1002(), noisy, np.linspace(-0.015, 0.015, 101)))
    assert msg.startswith("contact geometry S1002/noisy 1:40: no wheelset roll puts both wheels on their rails at y = ")
    assert "of 101 lateral displacements): check that the profiles are a smooth wheel and rail" in msg
    # an upside-down rail head
    flipped = RailProfile("flipped", r.u, -r.height - 0.02)
    msg = _geometry_error(lambda: contact_geometry(s1002(), flipped, Y5[::50]))
    assert "S1002/flipped 1:40: no wheelset roll puts both wheels on their rails" in msg


def test_rail_that_does_not_reach_the_gauge_depth():
    r = rail_60e1()
    top = np.abs(r.u) < 0.02
    shallow = RailProfile("shallow", r.u[top], r.height[top])
    msg = _geometry_error(lambda: contact_geometry(s1002(), shallow, Y5))
    assert "rail 'shallow': its gauge side reaches only 1.68 mm below the rail top" in msg
    assert "the gauge is measured 14 mm below it" in msg


def test_grids_and_the_contact_search_have_a_memory_budget():
    w, r = s1002(), rail_60e1()
    msg = _geometry_error(lambda: contact_geometry(w, r, Y5, wheel_step=1e-9))
    assert "the wheel resampled at 1e-09 m would have 1.3e+08 points, more than the limit of 1000000" in msg
    assert "use a larger wheel_step" in msg
    msg = _geometry_error(lambda: profile_pair(points=100_001))
    assert "the contact search over 100001 lateral displacements x 693 wheel points would need 4.13 GiB" in msg
    assert "over the 2 GiB memory budget: use fewer lateral displacements (table points)" in msg
    msg = _geometry_error(lambda: profile_pair(points=10**9))
    assert "points must lie in [2, 100001], got 1000000000: use fewer table points" in msg
    assert "half_range" in _geometry_error(lambda: profile_pair(half_range=5.0))
    assert "within +-0.1 m" in _geometry_error(lambda: contact_geometry(w, r, np.array([0.0, 2.0])))
    assert "finite" in _geometry_error(lambda: contact_geometry(w, r, np.array([0.0, np.nan])))


def test_pair_without_an_equivalent_conicity_names_the_pair(tmp_path):
    from test_profiles import S1002_FILE, map_points, reference_text

    # a 0.5 mm step across the tread: delta_r changes sign inside the 1 mm orbit
    p = tmp_path / "step.prw"
    p.write_text(map_points(reference_text(S1002_FILE), lambda y, z: f"{y!r} {z + 0.5 * (y < -20.0)!r}"))
    msg = _geometry_error(lambda: profile_pair(str(p), "60E1", points=101))
    assert msg.startswith(f"contact geometry {p}/60E1 1:40: no equivalent conicity: amplitude 0.001 m")
    assert "check that the profiles are a smooth wheel and rail" in msg


def test_pair_memo_reads_an_edited_file_again(tmp_path):
    from test_profiles import S1002_FILE, reference_text

    p = tmp_path / "wheel.prw"
    p.write_text(reference_text(S1002_FILE), encoding="utf-8")
    first = profile_pair(str(p), "60E1", points=101)
    assert profile_pair(str(p), "60E1", points=101) is first  # memoised
    # the same size and modification time, another content: the memo must not serve the old pair
    stat = p.stat()
    p.write_text(reference_text(S1002_FILE).replace("    point.end\n", "    point.xxx\n"), encoding="utf-8")
    os.utime(p, ns=(stat.st_atime_ns, stat.st_mtime_ns))
    assert p.stat().st_size == stat.st_size and p.stat().st_mtime_ns == stat.st_mtime_ns
    with pytest.raises(ValueError, match="point.xxx"):
        profile_pair(str(p), "60E1", points=101)
