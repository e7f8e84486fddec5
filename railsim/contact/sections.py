"""Wheel and rail profiles placed in track coordinates at a few lateral shifts of the wheelset, with the contact points.

In: a wheel and a rail profile (:mod:`railsim.contact.profile`), the track
(:class:`railsim.contact.geometry.Track`) and the lateral displacements to draw.
Out: one :class:`Section` per displacement: the right and left wheel and rail
as (Y, Z) polylines in track coordinates (Y to the right, Z up, origin at
the track centre on the rail-top level), with the wheelset rolled and lifted
as the contact geometry solves it, and the two contact points.  It is what
``railsim contact --plot`` draws beside the contact functions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railsim.contact.geometry import Track, _rail_track, contact_geometry
from railsim.contact.profile import cant


@dataclass
class Section:
    """The wheelset on its rails at one lateral displacement (track coordinates [m])."""

    y: float
    wheel_right: tuple[np.ndarray, np.ndarray]
    wheel_left: tuple[np.ndarray, np.ndarray]
    rail_right: tuple[np.ndarray, np.ndarray]
    rail_left: tuple[np.ndarray, np.ndarray]
    contact_right: tuple[float, float]
    contact_left: tuple[float, float]
    contact_angle_right: float
    roll: float


def wheelset_sections(wheel, rail, shifts, *, track: Track | None = None, step: float = 2e-4) -> list[Section]:
    """The profile pair placed at the lateral displacements ``shifts`` [m] (increasing).

    The roll and the contact points are those of
    :func:`railsim.contact.geometry.contact_geometry`; the axle's level is
    such that the wheel passes through its contact point on the rail.  The
    wheel profile is drawn every ``step`` [m].
    """
    track = Track() if track is None else track
    y = np.asarray(shifts, dtype=float)
    g = contact_geometry(wheel, rail, y, track=track)
    ru, rh = cant(rail, track.inclination)
    rail_Y, rail_Z = _rail_track(np.asarray(ru), np.asarray(rh), track)
    s = np.arange(wheel.s[0], wheel.s[-1], step)
    h = np.asarray(wheel.height_at(s), dtype=float)
    r0 = float(wheel.nominal_radius)
    tape = 0.5 * track.flange_back_spacing + wheel.flange_back
    out = []
    for k, yy in enumerate(y):
        phi = -float(g.roll[k])  # + lifts the right side (the geometry's own rotation)
        c, sn = np.cos(phi), np.sin(phi)
        # the axle level that puts the right wheel's contact point on the rail
        yw, zw = tape + g.right.s[k], -float(g.right.radius[k])
        yc = float(g.right.Y[k])
        level = float(np.interp(yc, rail_Y, rail_Z)) - (yw * sn + zw * c)

        def placed(mirror: float, yy=yy, c=c, sn=sn, level=level) -> tuple[np.ndarray, np.ndarray]:
            wy, wz = mirror * (tape + s), -(r0 + h)
            return yy + wy * c - wz * sn, level + wy * sn + wz * c

        zr_left = float(np.interp(-float(g.left.Y[k]), rail_Y, rail_Z))
        out.append(
            Section(
                y=float(yy),
                wheel_right=placed(1.0),
                wheel_left=placed(-1.0),
                rail_right=(rail_Y, rail_Z),
                rail_left=(-rail_Y, rail_Z),
                contact_right=(yc, float(np.interp(yc, rail_Y, rail_Z))),
                contact_left=(float(g.left.Y[k]), zr_left),
                contact_angle_right=float(g.right.angle[k]),
                roll=float(g.roll[k]),
            )
        )
    return out
