"""The contact figure of ``railsim contact --plot``: contact functions, equivalent conicity, profiles in place.

In: the contact functions over the lateral displacement (a profile pair's
:class:`~railsim.contact.geometry.ContactGeometry` or a tabulated
:class:`~railsim.contact.table_file.TabulatedContact`), the equivalent
conicity against the amplitude, and optionally the placed profiles
(:func:`railsim.contact.sections.wheelset_sections`).
Out: one figure: (a) Δr = r_R − r_L, (b) the contact angles of both wheels,
(c) the wheelset roll, (d) the equivalent conicity (EN 15302) against the
amplitude, and below, for a profile pair, the right wheel on its rail at a
few lateral shifts with the contact points.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from railsim.plots.figures import _figure_function, _pyplot, _save


@dataclass
class ContactCurves:
    """Contact functions to draw, SI units: y, Δr, the contact angles, the roll; a name."""

    y: np.ndarray
    delta_r: np.ndarray
    angle_left: np.ndarray
    angle_right: np.ndarray
    roll: np.ndarray
    name: str

    @classmethod
    def of(cls, contact) -> ContactCurves:
        """From a :class:`ContactGeometry` or a :class:`TabulatedContact`."""
        from railsim.contact.table_file import TabulatedContact

        if isinstance(contact, TabulatedContact):
            angles = contact.left["delta"], contact.right["delta"]
        else:
            angles = contact.left.angle, contact.right.angle
        return cls(contact.y, contact.delta_r, *angles, contact.roll, contact.description)


def plot_contact_overview(contact, conicity: dict[float, float], path: str | Path, sections=None) -> Path:
    """Write :func:`contact_overview_figure` to ``path`` (atomically)."""
    return _save(contact_overview_figure(contact, conicity, sections), _pyplot(), path)


@_figure_function
def contact_overview_figure(contact, conicity: dict[float, float], sections=None):
    """The contact figure (module docstring), laid out and unsaved.

    Parameters
    ----------
    contact : ContactGeometry or TabulatedContact
        The contact functions.
    conicity : dict of float to float
        Equivalent conicity [-] by amplitude [m].
    sections : list of Section, optional
        The placed profiles; without them the bottom row says that the profiles are not known.
    """
    plt = _pyplot()
    c = ContactCurves.of(contact)
    fig = plt.figure(figsize=(14, 8.4) if sections else (14, 4.4))
    grid = fig.add_gridspec(2, 4, height_ratios=(1.0, 1.25)) if sections else fig.add_gridspec(1, 4)
    y_mm = 1e3 * c.y
    ax = fig.add_subplot(grid[0, 0])
    ax.plot(y_mm, 1e3 * c.delta_r, lw=1.2)
    ax.set(xlabel="lateral displacement y [mm]", ylabel="Δr = r_R − r_L [mm]", title="(a) rolling-radius difference")
    ax = fig.add_subplot(grid[0, 1])
    ax.plot(y_mm, np.degrees(c.angle_right), lw=1.2, label="right wheel δ_R")
    ax.plot(y_mm, np.degrees(c.angle_left), lw=1.2, ls="--", label="left wheel δ_L")
    ax.set(xlabel="lateral displacement y [mm]", ylabel="contact angle [°]", title="(b) contact angles")
    ax.legend(loc="upper left", fontsize=8)
    ax = fig.add_subplot(grid[0, 2])
    ax.plot(y_mm, 1e3 * c.roll, lw=1.2)
    ax.set(
        xlabel="lateral displacement y [mm]", ylabel="wheelset roll φ_w [mrad]", title="(c) roll (+ right side down)"
    )
    ax = fig.add_subplot(grid[0, 3])
    if conicity:
        amps = sorted(conicity)
        ax.plot([1e3 * a for a in amps], [conicity[a] for a in amps], "o-", ms=3, lw=1.2)
        if 0.003 in conicity:
            ax.annotate(
                f"{conicity[0.003]:.3f} at 3 mm",
                (3.0, conicity[0.003]),
                xytext=(8, 8),
                textcoords="offset points",
                fontsize=8,
            )
    ax.set(xlabel="amplitude ŷ [mm]", ylabel="equivalent conicity tan γ_e [-]", title="(d) EN 15302 conicity")
    for a in fig.axes:
        a.grid(alpha=0.3)
    if sections:
        _sections_panel(fig.add_subplot(grid[1, :]), sections, plt)
        fig.suptitle(f"wheel–rail contact {c.name}", fontsize=11)
    else:
        fig.suptitle(f"wheel–rail contact {c.name} (tabulated functions: the profiles are not known)", fontsize=11)
    return fig


def _sections_panel(ax, sections, plt) -> None:
    """(e): the right wheel on its rail at each shift, with its contact point."""
    colours = plt.get_cmap("viridis")(np.linspace(0.0, 0.85, len(sections)))
    ry, rz = sections[0].rail_right
    ax.plot(1e3 * ry, 1e3 * rz, color="0.35", lw=1.6, label="right rail")
    for sec, colour in zip(sections, colours, strict=True):
        wy, wz = sec.wheel_right
        ax.plot(1e3 * wy, 1e3 * wz, color=colour, lw=1.0, label=f"wheel at y = {1e3 * sec.y:g} mm")
        cy, cz = sec.contact_right
        ax.plot(1e3 * cy, 1e3 * cz, "o", color=colour, ms=5)
    centre = 1e3 * float(ry[np.argmax(rz)])
    ax.set_xlim(centre - 55.0, centre + 45.0)
    ax.set_ylim(-40.0, 25.0)
    ax.set_aspect("equal", adjustable="box")
    ax.legend(loc="upper left", fontsize=8, ncols=2)
    ax.set(
        xlabel="lateral position from the track centre Y [mm]",
        ylabel="height above the rail top Z [mm]",
        title="(e) right wheel on its rail, contact points marked",
    )
    ax.grid(alpha=0.3)
