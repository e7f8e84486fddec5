"""The flanged cone ``flanged-cone:<lambda>``: profile, tread geometry, flange contact, names and conicity.

Default track throughout: 60E1 rails inclined 1:40, gauge 1435 mm (14 mm below the rail top),
flange-back spacing 1360 mm.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO
from scipy.optimize import brentq

from railsim.contact.flanged_cone import (
    FLANK_END_MM,
    ROOT_CENTRE_MM,
    ROOT_RADIUS_MM,
    flanged_cone,
    flanged_cone_radius_increment_mm,
    flanged_cone_shape,
)
from railsim.contact.geometry import ContactGeometry, Track, contact_geometry
from railsim.contact.names import split_pair as _split_pair
from railsim.contact.pair import profile_pair
from railsim.contact.profile import cant
from railsim.contact.profile_io import WHEEL_NAMES, load_profile
from railsim.contact.standard_profiles import S1002_SECTIONS, conical, rail_60e1, s1002_radius_increment_mm

LAMBDAS = (0.01, 0.03, 0.1, 0.2, 0.3, 0.49)
#: Conicities of the flange-contact table in the report.
REPORT_LAMBDAS = (0.03, 0.05, 0.08, 0.12, 0.15, 0.2)
R0 = 0.46  # the generator's default tape-circle radius [m]
TRACK = Track()


@pytest.fixture(scope="module")
def rail():
    return rail_60e1()


def two_way_geometry(lam: float, rail, y: np.ndarray, r0: float = R0) -> tuple[ContactGeometry, ContactGeometry]:
    """Flanged cone and the flangeless cone of the same conicity on the same rail and track."""
    return contact_geometry(flanged_cone(lam, r0), rail, y), contact_geometry(conical(lam, r0), rail, y)


# ---------------------------------------------------------------------------
# The profile
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("lam", LAMBDAS)
def test_tread_is_the_exact_cone_through_the_tape_circle(lam):
    w = flanged_cone(lam)
    shape = flanged_cone_shape(lam)
    assert w.s[0] == pytest.approx(-0.070, abs=1e-15) and w.s[-1] == pytest.approx(0.060, abs=1e-15)
    assert w.flange_back == 0.070 and w.height_at(0.0) == 0.0
    # the cone reaches well inside the -15 mm needed for tread contact up to |y| ~ 8 mm
    assert -32.1 < shape.tangent < -26.2
    tread = w.s >= shape.tangent * 1e-3
    assert w.s[tread][0] == shape.tangent * 1e-3  # the tangency point is a sample
    np.testing.assert_allclose(w.height[tread], -lam * w.s[tread], rtol=0, atol=1e-15)
    # the PCHIP interpolant is exactly linear on every interval not touching the tangency point
    s = np.linspace(w.s[tread][1], w.s[-1], 20001)
    np.testing.assert_allclose(w.height_at(s), -lam * s, rtol=0, atol=1e-15)


@pytest.mark.parametrize("lam", LAMBDAS)
def test_join_is_c1_with_a_monotone_slope(lam):
    shape = flanged_cone_shape(lam)
    F = lambda S: np.asarray(flanged_cone_radius_increment_mm(S, lam))  # noqa: E731
    for x in (shape.tangent, FLANK_END_MM):  # cone/arc and arc/flank (the S1002 D/E boundary)
        # value: the two one-sided limits agree to far below 1e-9 m
        d = 1e-9  # mm
        assert abs(F(x + d) - F(x - d)) * 1e-3 < 1e-9
        # slope: one-sided difference quotients agree to the sampling resolution |F''| h
        h = 1e-4  # mm
        left, right = (F(x) - F(x - h)) / h, (F(x + h) - F(x)) / h
        fpp_max = (1 + 2.75**2) ** 1.5 / ROOT_RADIUS_MM  # largest |F''| on the R13 arc [1/mm]
        assert abs(right - left) < 2 * fpp_max * h, x
    assert (F(shape.tangent + 1e-4) - F(shape.tangent)) / 1e-4 == pytest.approx(-lam, abs=1e-10)  # rounding
    # fine sampling from the flank well into the tread: no jump, slope non-increasing towards the flange
    S = np.arange(FLANK_END_MM - 1.0, shape.tangent + 2.0, 1e-4)
    f = F(S)
    slope = np.diff(f) / 1e-4
    assert np.max(np.abs(np.diff(f))) * 1e-3 < 2.75 * 1e-4 * 1e-3 + 1e-12  # |dF| <= |F'|max h: no step anywhere
    # the slope rises from -tan 70 deg on the flank to -lambda on the cone; S1002's published sections D and E
    # meet with a 2e-9 mm step, which shows as a 2e-5 blip in these difference quotients
    sections = {sec.name: sec for sec in S1002_SECTIONS}
    step_de = abs(float(sections["D"].f(np.array([FLANK_END_MM]))[0] - sections["E"].f(np.array([FLANK_END_MM]))[0]))
    assert step_de < 3e-9
    assert np.all(np.diff(slope) >= -(2 * step_de / 1e-4 + 1e-9))
    assert slope[0] == pytest.approx(-2.747477419, abs=1e-6) and slope[-1] == pytest.approx(-lam, abs=1e-9)
    # the sampled profile (0.05 mm) follows the analytic one through the joins: PCHIP within 1e-7 m
    # (largest, 5e-8 m, where the R13 arc meets the flank); the not-a-knot spline slope rings by 0.004 at
    # the curvature jumps (0.0025 on the sampled S1002 itself) but never drops further below its running max
    w = flanged_cone(lam)
    s = np.linspace(-0.0395, 0.0, 39501)
    exact = np.asarray(flanged_cone_radius_increment_mm(s * 1e3, lam)) * 1e-3
    np.testing.assert_allclose(w.height_at(s), exact, rtol=0, atol=1e-7)
    slope = w.slope_at(s)
    assert np.max(np.maximum.accumulate(slope) - slope) < 5e-3


@pytest.mark.parametrize("lam", LAMBDAS)
def test_flange_is_s1002_lifted_by_the_documented_constant(lam):
    shape = flanged_cone_shape(lam)
    sc, fc = ROOT_CENTRE_MM
    c = 13.0 * math.hypot(1.0, lam) - 16.446 + 26.210665 * lam  # module docstring
    assert shape.shift == pytest.approx(c, abs=1e-12)
    assert shape.tangent == pytest.approx(sc - 13.0 * lam / math.hypot(1.0, lam), abs=1e-12)
    assert shape.flange_height == pytest.approx(11.554 + 13.0 * math.hypot(1.0, lam) + 26.210665 * lam, abs=1e-12)
    # sections D (flange root, R13), E (70 deg flank), F, G (flange tip) and H (flange back)
    S = np.linspace(-70.0, -35.0, 35001)[:-1]  # S1002 switches to its tread polynomial C at -35 mm
    F = np.asarray(flanged_cone_radius_increment_mm(S, lam))
    np.testing.assert_allclose(F * 1e-3, (np.asarray(s1002_radius_increment_mm(S)) + c) * 1e-3, rtol=0, atol=1e-9)
    assert flanged_cone_radius_increment_mm(-55.0, lam) == pytest.approx(shape.flange_height, abs=1e-9)
    # between -35 mm and the tangency point the root is S1002's section-D circle continued
    d_circle = {sec.name: sec for sec in S1002_SECTIONS}["D"].f
    S = np.linspace(-35.0, shape.tangent, 1001)
    np.testing.assert_allclose(
        np.asarray(flanged_cone_radius_increment_mm(S, lam)), d_circle(S) + c, rtol=0, atol=1e-12
    )
    # the sampled profile carries the same numbers
    w = flanged_cone(lam)
    flange = w.s < -0.035
    expect = (np.asarray(s1002_radius_increment_mm(w.s[flange] * 1e3)) + c) * 1e-3
    np.testing.assert_allclose(w.height[flange], expect, rtol=0, atol=1e-9)


def test_bad_conicities_give_one_line_value_errors():
    for bad in (0.0, -0.1, 0.5, float("nan"), float("inf"), "abc"):
        with pytest.raises(ValueError, match="flanged_cone: conicity") as e:
            flanged_cone(bad)  # type: ignore[arg-type]
        assert "\n" not in str(e.value)


# ---------------------------------------------------------------------------
# Tread geometry: Δr = 2 λ_e y
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("lam", [0.03, 0.1, 0.2])
def test_without_roll_coupling_the_tread_gives_exactly_two_lambda_y(lam, rail):
    y = np.linspace(-0.005, 0.005, 501)
    g = contact_geometry(flanged_cone(lam), rail, y, roll_coupling=False)
    np.testing.assert_allclose(g.delta_r, 2 * lam * y, rtol=0, atol=1e-9)


def lambda_e_closed_form(lam: float, b: float, rail_radius: float, r0: float) -> float:
    """First-order roll-corrected conicity of a cone on a rail of transverse radius ``rail_radius`` [-].

    Both wheels of a wheelset with cone generators of slope λ touch circles of radius R_r whose
    contact points are ±b from the track centre and r0 below the axle.  For a lateral shift y and
    a roll φ (right side up) the cone lines stay tangent to the circles; to first order in y, φ:

    - the height condition of the two sides gives φ = λ y / (b − λ r0)
      (the circle centres sit at Y_c = b + λ R_r, Z_c = −(r0 + R_r), and Y_c + λ Z_c = b − λ r0);
    - the feet of the perpendiculars from the centres move along each axle by ∓y and ±(r0 + R_r) φ,
      so Δr = λ (s_L − s_R) = 2 λ (y + (r0 + R_r) φ).

    Hence Δr = 2 λ_e y with λ_e = λ (b + λ R_r) / (b − λ r0).  For a knife-edge rail (R_r = 0)
    this is the ``roll_coupling`` docstring's Δr = 2λ(y cos φ + h sin φ) to first order.
    """
    return lam * (b + lam * rail_radius) / (b - lam * r0)


@pytest.mark.parametrize("lam", [0.03, 0.1, 0.2])
def test_tread_delta_r_is_the_roll_corrected_cone(lam, rail):
    """Below flange contact the flanged cone's Δr is the pure cone's, and that is 2 λ_e y.

    λ_e is established twice, independently of the flanged cone: (1) the least-squares slope of
    Δr/2 of the flangeless ``conical(λ)`` wheel on the same rail and track through
    ``contact_geometry`` (validated against the closed-form tangency solution in
    tests/test_contact_geometry.py), (2) the first-order closed form of
    :func:`lambda_e_closed_form` (0.1 % apart: second-order terms in λ and the contact shift
    on the rail).  Tolerances: flanged cone vs pure cone 1e-12 m (identical tread and wheel
    sampling: they agree to 2e-16 m); vs 2 λ_e y 1e-8 m (the roll-coupled Δr is linear in y to
    4e-9 m over |y| <= 5.5 mm).
    """
    y = np.linspace(-0.0055, 0.0055, 1101)
    g, cone = two_way_geometry(lam, rail, y)
    # all tread: flange contact starts beyond 5.79 mm for lambda <= 0.2
    assert g.jumps()["right"].size == 0 and g.jumps()["left"].size == 0
    np.testing.assert_allclose(g.delta_r, cone.delta_r, rtol=0, atol=1e-12)
    lam_e = float(np.dot(y, cone.delta_r) / (2 * np.dot(y, y)))
    np.testing.assert_allclose(g.delta_r, 2 * lam_e * y, rtol=0, atol=1e-8)
    k0 = int(np.argmin(np.abs(y)))
    rail_radius = 1.0 / cone.right.curvature_rail[k0]  # R300 crown (lambda 0.03) or R80 arc (0.1, 0.2)
    assert rail_radius == pytest.approx(0.3 if lam < 0.035 else 0.08, rel=1e-3)
    assert lam_e == pytest.approx(lambda_e_closed_form(lam, cone.contact_spacing, rail_radius, R0), rel=1e-3)
    assert lam_e > lam * 1.03  # the roll coupling is not negligible
    if lam == 0.1:
        assert lam_e == pytest.approx(0.1078, abs=1e-4)


# ---------------------------------------------------------------------------
# Flange contact
# ---------------------------------------------------------------------------


def rail_in_track(track: Track) -> tuple[np.ndarray, np.ndarray]:
    """Right 60E1 rail canted, in track coordinates: (Y [m], Z [m] up, 0 at the rail top).

    The gauge point is the innermost point of the gauge side 14 mm below the top, placed at gauge/2.
    """
    u, z = cant(rail_60e1(), track.inclination)
    top = int(np.argmax(z))
    gauge_side_u, gauge_side_z = u[: top + 1], z[: top + 1]
    k = int(np.nonzero(gauge_side_z >= -0.014)[0][0])
    u14 = np.interp(-0.014, gauge_side_z[k - 1 : k + 1], gauge_side_u[k - 1 : k + 1])
    return u - u14 + 0.5 * track.gauge, z


def flange_clearance(lam: float, r0: float = R0, track: Track = TRACK, step_mm: float = 5e-3) -> float:
    """Brute force: the smallest lateral shift [m] at which the flange side of the wheel touches the rail.

    The wheels are the analytic profile sampled every ``step_mm``; for a shift y the rigid wheelset
    is rolled (bisection on φ) until both wheels' lowest gaps to their rails are equal.  The
    clearance is the y at which the lowest gap of the right wheel's points flange-side of the
    cone/arc tangency (root arc, flank, flange) equals the right wheel's overall lowest gap.
    """
    Y_rail, Z_rail = rail_in_track(track)
    S = np.arange(-70.0, 60.0, step_mm)
    s = S * 1e-3
    h = np.asarray(flanged_cone_radius_increment_mm(S, lam)) * 1e-3
    tape = 0.5 * track.flange_back_spacing + 0.070
    flange = S < flanged_cone_shape(lam).tangent

    def gaps(y: float, phi: float, side: float) -> np.ndarray:
        Yw, Zw = side * (tape + s), -(r0 + h)
        c, sn = math.cos(phi), math.sin(phi)
        Y, Z = y + Yw * c - Zw * sn, Yw * sn + Zw * c
        return Z - np.interp(side * Y, Y_rail, Z_rail, left=-10.0, right=-10.0)

    def flange_gap(y: float) -> float:
        phi = brentq(lambda p: gaps(y, p, -1.0).min() - gaps(y, p, 1.0).min(), -0.02, 0.02, xtol=1e-14)
        g = gaps(y, phi, 1.0)
        return float(g[flange].min() - g.min())

    return brentq(lambda y: flange_gap(y) - 1e-12, 0.0, 0.012, xtol=1e-8)


@pytest.mark.parametrize("lam", REPORT_LAMBDAS)
def test_flange_jump_is_where_the_flange_closes_its_clearance(lam, rail):
    """``jumps()`` (0.01 mm grid) equals the brute-force flange clearance to 0.02 mm.

    Clearances found (r0 = 0.46 m, default track): 7.14, 6.91, 6.64, 6.32, 6.10, 5.79 mm for
    λ = 0.03, 0.05, 0.08, 0.12, 0.15, 0.2.
    """
    y_c = flange_clearance(lam)
    y = np.linspace(0.004, 0.008, 401)
    g = contact_geometry(flanged_cone(lam), rail, y)
    jumps = g.jumps()["right"]
    assert jumps.size == 1 and g.jumps()["left"].size == 0
    assert jumps[0] == pytest.approx(y_c, abs=2e-5)
    k = int(np.searchsorted(y, jumps[0]))
    # from the cone (contact angle = lambda) straight onto the 70 deg flank E
    assert g.right.angle[k - 1] == pytest.approx(math.atan(lam), abs=2e-3)
    assert g.right.angle[k] == pytest.approx(math.atan(2.747477419), abs=2e-3)
    assert -39.77 < 1e3 * g.right.s[k] < FLANK_END_MM
    assert np.all(g.right.s[:k] * 1e3 > flanged_cone_shape(lam).tangent + 3.0)  # tread contact stays on the cone
    expected = {0.03: 7.14, 0.05: 6.91, 0.08: 6.64, 0.12: 6.32, 0.15: 6.10, 0.2: 5.79}[lam]
    assert 1e3 * y_c == pytest.approx(expected, abs=0.006)


# ---------------------------------------------------------------------------
# Names, pairs, vehicle, conicity
# ---------------------------------------------------------------------------


def test_names_are_accepted_case_insensitively():
    assert "flanged-cone:<lambda>" in WHEEL_NAMES
    w = load_profile(" Flanged-Cone:0.05 ", "wheel")
    assert w.name == "flanged-cone:0.05"
    np.testing.assert_array_equal(w.height, flanged_cone(0.05).height)


def test_bad_names_give_one_line_value_errors():
    cases = [
        (lambda: load_profile("flanged-cone:abc", "wheel"), "bad conicity 'abc'"),
        (lambda: load_profile("flanged-cone:-1", "wheel"), "0 < lambda < 0.5"),
        (lambda: load_profile("flanged-cone:", "wheel"), "bad conicity ''"),
        (lambda: load_profile("flanged-cone:0.05", "rail"), "is a wheel profile"),
        (lambda: profile_pair("S1002", "flanged-cone:0.05"), "unknown rail profile"),
        (lambda: _split_pair("nowheel/60E1"), "expected WHEEL/RAIL"),
    ]
    for call, message in cases:
        with pytest.raises(ValueError, match=message) as e:
            call()
        assert "\n" not in str(e.value)


def test_split_pair_handles_names_bare_wheels_and_absolute_paths(tmp_path):
    w, r = tmp_path / "w.prw", tmp_path / "r.prr"
    w.write_text("")
    r.write_text("")
    assert _split_pair("S1002/60E1") == ("S1002", "60E1")
    assert _split_pair("flanged-cone:0.05") == ("flanged-cone:0.05", "60E1")
    assert _split_pair("flanged-cone:0.05/60E1") == ("flanged-cone:0.05", "60E1")
    assert _split_pair("flanged-cone:0.05/path/to/rail.prr") == ("flanged-cone:0.05", "path/to/rail.prr")
    assert _split_pair(f"{w}/{r}") == (str(w), str(r))  # /tmp/.../w.prw//tmp/.../r.prr
    assert _split_pair(f"{w}/UIC60") == (str(w), "UIC60")
    assert _split_pair(str(w)) == (str(w), "60E1")


def test_pair_conicity_is_the_roll_corrected_tread_conicity(rail):
    """EN 15302 (Klingel) conicity of the pair at 1–6 mm equals λ_e of the pure cone.

    r0 = 0.43 m (the vehicle's).  Δr is linear on the tread, so the Klingel integral returns
    its slope; the tolerance 2e-4 covers the 0.01 mm table and the 3e-5 non-linearity.
    """
    pair = profile_pair("flanged-cone:0.05", "60E1")
    assert pair.description == "flanged-cone:0.05/60E1 1:40"
    y = np.linspace(-0.004, 0.004, 401)
    cone = contact_geometry(conical(0.05, 0.43), rail, y)
    lam_e = float(np.dot(y, cone.delta_r) / (2 * np.dot(y, y)))
    assert lam_e == pytest.approx(0.0525, abs=1e-4)
    for amplitude in (0.001, 0.002, 0.003, 0.004, 0.006):
        assert pair.conicity[amplitude] == pytest.approx(lam_e, abs=2e-4), amplitude
    assert pair.conicity[0.008] > 0.3  # an 8 mm orbit hits the flange (clearance 6.9 mm)


def test_vehicle_installs_the_named_pair():
    import railsim

    model = railsim.load_vehicle(aero="none", contact="flanged-cone:0.05")
    table = model.contact_table
    assert table.description == "flanged-cone:0.05/60E1 1:40"
    assert model.info()["contact"] == "flanged-cone:0.05/60E1 1:40"
    pair = profile_pair(
        "flanged-cone:0.05",
        "60E1",
        nominal_radius=model.params["r_0"],
        normal_load=model.params["N_0"],
        young_modulus=model.params["E_mod"],
        poisson=model.params["nu"],
    )
    assert table is pair.table  # the contact-geometry pair, memoised
    assert railsim.load_vehicle(aero="none", contact="flanged-cone:0.05/60E1").contact_table is table


def test_cli_contact_accepts_the_flanged_cone():
    railsim_exe = str(Path(sys.executable).parent / "railsim")
    args = [railsim_exe, "contact", "--wheel", "flanged-cone:0.05", "--points", "801", "--y-max-mm", "8", "--json"]
    r = subprocess.run(args, capture_output=True, text=True, cwd=REPO, env=os.environ)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["pair"] == "flanged-cone:0.05/60E1 1:40"
    assert d["equivalent_conicity"]["3"] == pytest.approx(0.0525, abs=3e-4)
    assert len(d["jumps_right"]) == 1 and 6.85e-3 < d["jumps_right"][0] < 7.0e-3
