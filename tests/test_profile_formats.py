"""Profile files as engineers have them: MiniProf .whl/.ban, and options for mirrored, z-down or metre files."""

from __future__ import annotations

import numpy as np
import pytest

from railsim.contact.profile import ProfileError
from railsim.contact.profile_io import load_profile, split_options
from railsim.contact.standard_profiles import rail_60e1, s1002

HEADER = """MPTypeNo=MP2
ProgramName=MiniProf
ColumnDef=X,Y
XYPoints={n}
XOffset=0
YOffset=0
"""


def _points(profile, n: int = 1601, stop=None):
    x = np.linspace(profile.s[0] if hasattr(profile, "s") else profile.u[0], stop or _last(profile), n)
    return x, np.asarray(profile.height_at(x))


def _last(profile):
    return profile.s[-1] if hasattr(profile, "s") else profile.u[-1]


def _miniprof(path, x_mm, z_mm, header=HEADER):
    rows = "\n".join(f"{a:.5f} {b:.5f}" for a, b in zip(x_mm, z_mm))
    path.write_text(header.format(n=len(x_mm)) + "\n" + rows + "\n")
    return str(path)


def test_split_options():
    assert split_options("w.txt") == ("w.txt", (False, None, None))
    assert split_options(" a b/w.txt [mirror, z=down,units=m] ") == ("a b/w.txt", (True, "down", "m"))
    with pytest.raises(ProfileError, match=r"unknown profile option 'zdown'.*mirror, z=up\|down and units=mm\|m"):
        split_options("w.txt[zdown]")


def test_miniprof_wheel_from_its_flange_back_with_z_down(tmp_path):
    ref = s1002()
    s, h = _points(ref)
    # MiniProf: X from the flange back (mm), the flange pointing down
    path = _miniprof(tmp_path / "w.whl", 1e3 * (s - s[0]), -1e3 * h)
    w = load_profile(path, "wheel")
    assert w.flange_back == pytest.approx(0.070)
    probe = np.linspace(-0.06, 0.05, 23)
    shift = ref.flange_back - 0.070  # the file's origin is the flange back, the tape circle 70 mm from it
    np.testing.assert_allclose(w.height_at(probe), ref.height_at(probe + shift) - ref.height_at(shift), atol=2e-6)


def test_miniprof_wheel_measured_from_the_other_side_is_turned(tmp_path):
    ref = s1002()
    s, h = _points(ref)
    path = _miniprof(tmp_path / "m.whl", -1e3 * s, 1e3 * h)  # lateral axis towards the flange
    w = load_profile(path, "wheel")
    probe = np.linspace(-0.05, 0.05, 21)
    np.testing.assert_allclose(w.height_at(probe), ref.height_at(probe), atol=2e-6)


def test_miniprof_rail_and_its_column_definition(tmp_path):
    ref = rail_60e1()
    u, z = _points(ref, 1201)
    header = HEADER.replace("ColumnDef=X,Y", "ColumnDef=A,X,Y")
    rows = "\n".join(f"0.0 {a:.5f} {b:.5f}" for a, b in zip(1e3 * u, -1e3 * z))  # heights down
    path = tmp_path / "r.ban"
    path.write_text(header.format(n=u.size) + "\n" + rows + "\n")
    r = load_profile(str(path), "rail")
    probe = np.linspace(u[0] + 1e-3, u[-1] - 1e-3, 17)
    np.testing.assert_allclose(r.height_at(probe), ref.height_at(probe), atol=2e-6)


def test_a_miniprof_header_after_the_points_is_one_line(tmp_path):
    s, h = _points(s1002(), 401)
    path = _miniprof(tmp_path / "b.whl", 1e3 * (s - s[0]), 1e3 * h)
    with open(path, "a") as f:
        f.write("Comment=late\n")
    with pytest.raises(ProfileError, match=r"b\.whl: line \d+: header key 'Comment' after the points"):
        load_profile(path, "wheel")


@pytest.mark.parametrize(
    ("options", "transform"),
    [
        ("[mirror]", lambda s, h: (-s, h)),
        ("[z=down]", lambda s, h: (s, -h)),
        ("[units=m]", lambda s, h: (1e-3 * s, 1e-3 * h)),
        ("[mirror,z=down]", lambda s, h: (-s, -h)),
    ],
)
def test_options_undo_what_the_file_does(tmp_path, options, transform):
    ref = s1002()
    s, h = _points(ref)
    x, z = transform(1e3 * s, 1e3 * h)
    path = tmp_path / "w.txt"
    path.write_text("\n".join(f"{a:.9f} {b:.9f}" for a, b in zip(x, z)) + "\n")
    if options != "[units=m]":
        with pytest.raises(ProfileError, match=r"FILE\[(mirror|z=down)\] on the command line"):
            load_profile(str(path), "wheel")
    w = load_profile(f"{path}{options}", "wheel")
    probe = np.linspace(-0.06, 0.05, 23)
    np.testing.assert_allclose(w.height_at(probe), ref.height_at(probe), atol=2e-6)


def test_options_work_in_a_contact_name(tmp_path):
    from railsim.contact.names import parse_contact

    ref = s1002()
    s, h = _points(ref)
    path = tmp_path / "w.txt"
    path.write_text("\n".join(f"{-a:.9f} {b:.9f}" for a, b in zip(1e3 * s, 1e3 * h)) + "\n")
    name = parse_contact(f"{path}[mirror]/60E1")
    assert (name.wheel, name.rail) == (f"{path}[mirror]", "60E1")
    with pytest.raises(ProfileError, match=r"options in brackets apply to profile files"):
        load_profile("S1002[mirror]", "wheel")
