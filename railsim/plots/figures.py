"""Figures (matplotlib, Agg backend): contact geometry (paper, Fig. 7), time histories, sections, spectra,
root loci, bifurcation diagrams and vibration forms.

States are stored in SI units (m, rad, m/s, rad/s) and drawn in mm and mrad
(:func:`display_unit`); every axis that shows a state says its unit. Which
states are drawn, their units and their velocities come from the model's
state roles (:mod:`railsim.model.state_roles`), never from their names.
"""

from __future__ import annotations

import functools
import os
import textwrap
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from railsim.errors import InputError
from railsim.model.state_roles import state_roles
from railsim.units import kmh


def _matplotlib():
    """matplotlib, with its configuration and font cache kept out of a home directory that does not exist.

    matplotlib writes ``~/.config/matplotlib`` and ``~/.cache/matplotlib``;
    with ``HOME=/nonexistent`` (a service account) it would create that
    directory.  Its files then go to railsim's per-user temporary cache.
    """
    if "MPLCONFIGDIR" not in os.environ:
        try:
            home_exists = Path.home().is_dir()
        except (RuntimeError, KeyError):
            home_exists = False
        if not home_exists:
            from modelgen.build import fallback_cache_root

            private = fallback_cache_root() / "matplotlib"
            private.mkdir(mode=0o700, parents=True, exist_ok=True)
            os.environ["MPLCONFIGDIR"] = str(private)
    import matplotlib

    return matplotlib


def _pyplot():
    matplotlib = _matplotlib()
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _figure_function(build):
    """Decorate a ``*_figure`` function: the figure it returns is laid out (:func:`_finish`), and the figures
    it opened are closed when it fails (pyplot keeps every open figure)."""

    @functools.wraps(build)
    def wrapper(*args, **kwargs):
        plt = _pyplot()
        before = set(plt.get_fignums())
        try:
            fig = build(*args, **kwargs)
            if not getattr(fig, "_railsim_finished", False):
                _finish(fig)
            return fig
        except BaseException:
            for number in set(plt.get_fignums()) - before:
                plt.close(number)
            raise

    return wrapper


#: Plot unit and factor from SI of each SI unit.
_DISPLAY_UNITS = {"m": (1e3, "mm"), "rad": (1e3, "mrad"), "m/s": (1e3, "mm/s"), "rad/s": (1e3, "mrad/s")}

#: Resolution of the written figures [dots per inch]; text sizes are checked at it.
FIGURE_DPI = 110

#: Fewer points than this in a Poincaré section or a stroboscopic map show no structure; the figures say so.
MIN_MAP_POINTS = 50


def display_unit(si_unit: str | None) -> tuple[float, str]:
    """Factor from SI and the unit in which a state of SI unit ``si_unit`` is drawn.

    Parameters
    ----------
    si_unit : str or None
        The state's SI unit (``m``, ``rad``, ``m/s``, ``rad/s``, ...) from its
        model's metadata (:func:`state_units`); None or "" when unknown.

    Returns
    -------
    factor : float
        Multiply the SI values by this (1e3 for m -> mm, rad -> mrad, m/s -> mm/s, rad/s -> mrad/s).
    unit : str
        The plot unit; ``si_unit`` itself (or "" when unknown) with factor 1 for other units.
    """
    if not si_unit:
        return 1.0, ""
    return _DISPLAY_UNITS.get(si_unit, (1.0, si_unit))


def state_label(name: str, si_unit: str | None = None) -> str:
    """Axis label of state ``name`` of SI unit ``si_unit`` with its plot unit, e.g. ``dpsi_w1 [mrad/s]`` (just
    the name when the unit is unknown)."""
    _, unit = display_unit(si_unit)
    return f"{name} [{unit}]" if unit else name


def _rate_label(name: str, si_unit: str | None) -> str:
    """Axis label of the time derivative of a state that has no velocity state, e.g. ``dy_hxL1/dt [mm/s]``."""
    _, unit = display_unit(si_unit)
    return f"d{name}/dt [{unit}/s]" if unit else f"d{name}/dt"


def _scaled(values, si_unit: str | None) -> np.ndarray:
    """SI values of a state of SI unit ``si_unit`` in its plot unit."""
    return display_unit(si_unit)[0] * np.asarray(values, dtype=float)


def state_units(result) -> dict[str, str]:
    """SI unit of every state of a result by name ("" where unknown), from its model's state roles.

    A result without its model (loaded from a file) has the roles its file stored.
    """
    if not list(getattr(result, "state_names", [])):
        return {}
    return state_roles(result).units


def plot_time_histories(
    result, path: str | Path, names=None, window: float | None = None, *, zoom: float | None = 0.5
) -> Path:
    """Time histories and phase trajectories of the lateral motions (paper, Figs. 9 and 12).

    One row per state. Left: the whole run x(t); middle: its last ``zoom``
    seconds (shaded on the left), where single oscillation cycles are
    readable; right: the velocity against the state over the final
    ``window`` seconds (all of the run for None). Units per state from
    its model (:func:`state_units`, :func:`display_unit`: y [mm], ẏ [mm/s], angles [mrad]).
    When the run holds its output channels (``simulate --outputs``), three
    more rows (:data:`FORCE_ROWS`): the wheel loads Q [kN], the lateral wheel
    forces Y [kN] and the quotients Y/Q [-] of both wheels of each leading
    wheelset (:func:`leading_wheel_channels`), over the run and its last
    ``zoom`` seconds, with their legend on the right.

    Parameters
    ----------
    result : SimulationResult
        The run; a state without a velocity state (its model's roles) is differentiated.
    path : path
        The figure to write.
    names : sequence of str, optional
        The states, one row each; by default the lateral displacements of
        the wheelsets, frames and car body
        (:func:`railsim.model.state_roles.lateral_displacements`).
    window : float, optional
        Final part of the run in the phase plots [s].
    zoom : float, optional
        Length of the zoom window [s]; None or 0 for no zoom column.
    """
    return _save(time_histories_figure(result, names=names, window=window, zoom=zoom), _pyplot(), path)


@_figure_function
def time_histories_figure(result, names=None, window: float | None = None, *, zoom: float | None = 0.5):
    """The figure of :func:`plot_time_histories`: laid out, unsaved (its arguments but ``path``)."""
    plt = _pyplot()
    roles = state_roles(result)
    names = roles.lateral() if names is None else tuple(names)
    forces = leading_wheel_channels(result)
    n_force = len(FORCE_ROWS) if forces else 0
    ncols = 3 if zoom else 2
    widths = [3, 2, 2] if zoom else [3, 2]
    nrows = len(names) + n_force
    fig, all_axes = plt.subplots(
        nrows,
        ncols,
        figsize=(4.6 * ncols, 1.6 * nrows + 1),
        squeeze=False,
        gridspec_kw={"width_ratios": widths},
    )
    axes = all_axes[: len(names)]
    sel = result.window(window)
    near = result.window(zoom) if zoom else None
    si = roles.units
    for row, name in enumerate(names):
        y = _scaled(result.dof(name), si.get(name))
        vname = roles.velocity_of(name)
        if vname is not None:
            v, vlabel = _scaled(result.dof(vname), si.get(vname)), state_label(vname, si.get(vname))
        else:
            v, vlabel = np.gradient(y, result.t), _rate_label(name, si.get(name))
        axes[row, 0].plot(result.t, y, lw=0.7)
        axes[row, 0].set_ylabel(state_label(name, si.get(name)))
        if zoom:
            axes[row, 0].axvspan(result.t[near][0], result.t[-1], color="0.85", lw=0)
            axes[row, 1].plot(result.t[near], y[near], lw=0.9)
        axes[row, -1].plot(y[sel], v[sel], lw=0.5)
        axes[row, -1].set_ylabel(vlabel)
        for ax in axes[row]:
            ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    if zoom:
        axes[0, 1].set_title(f"last {zoom:g} s", fontsize=9)
        axes[-1, 1].set_xlabel("t [s]")
    units = {display_unit(si.get(n))[1] for n in names}
    what = {"mm": "displacement", "mrad": "angle"}
    if len(units) == 1 and (unit := units.pop()):
        axes[-1, -1].set_xlabel(f"{what.get(unit, 'state')} of each row [{unit}]")
    else:
        axes[-1, -1].set_xlabel("state of each row (unit as on the left)")
    if window is not None:
        axes[0, -1].set_title(f"phase plot, last {window:g} s", fontsize=9)
    if n_force:
        _force_rows(result, forces, all_axes[len(names) :], near)
    fig.suptitle(_title(result))
    return fig


#: The wheel-force rows of :func:`plot_time_histories`: (output quantity, symbol, factor from SI, plot unit).
FORCE_ROWS = (
    ("wheel load", "Q", 1e-3, "kN"),
    ("lateral wheel force", "Y", 1e-3, "kN"),
    ("derailment quotient", "Y/Q", 1.0, "-"),
)


def leading_wheel_channels(result) -> dict[str, dict[tuple[str, str], int]]:
    """Output columns of the wheels of the leading wheelsets, per quantity of :data:`FORCE_ROWS`.

    The leading wheelset of each bogie (the first of its wheelsets in state
    order; the first wheelset of a vehicle without bogies), from the model's
    state roles; the columns from the channels' metadata
    (:func:`railsim.model.output_channels.wheel_channels`), never their names.

    Returns
    -------
    dict of str to dict
        Quantity -> ((wheelset, side) -> column of ``result.y``), for the
        quantities whose channels the run holds; empty when the run holds
        no output channels or they do not say what they are.
    """
    from railsim.model.output_channels import wheel_channels

    if getattr(result, "y", None) is None or not list(getattr(result, "output_names", [])):
        return {}
    roles = state_roles(result)
    leading = [wheelsets[0] for _frame, wheelsets in roles.bogies if wheelsets] or list(roles.bodies("wheelset"))[:1]
    out = {}
    for quantity, *_ in FORCE_ROWS:
        try:
            cols = wheel_channels(result, quantity)
        except InputError:
            return {}
        chosen = {key: j for key, j in cols.items() if key[0] in leading}
        if chosen:
            out[quantity] = chosen
    return out


def _force_rows(result, forces, rows, near) -> None:
    """Draw the :data:`FORCE_ROWS` of :func:`plot_time_histories` into ``rows`` (axes, one row per quantity):
    the run, its zoom (``near``: rows of the run, or None) and one legend for all rows on the right."""
    wheelsets = list(dict.fromkeys(body for cols in forces.values() for body, _side in cols))
    for axes, (quantity, symbol, factor, unit) in zip(rows, FORCE_ROWS, strict=True):
        for (body, side), j in forces.get(quantity, {}).items():
            style = {
                "color": f"C{wheelsets.index(body)}",
                "ls": "-" if side == "L" else "--",
                "lw": 0.7,
                "label": f"{'left' if side == 'L' else 'right'} wheel of {body}",
            }
            values = factor * np.asarray(result.y[:, j], dtype=float)
            axes[0].plot(result.t, values, **style)
            if near is not None:
                axes[1].plot(result.t[near], values[near], **style)
        label = f"{symbol} [{unit}]"
        for ax in axes[:-1]:
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        if near is not None:
            axes[0].axvspan(result.t[near][0], result.t[-1], color="0.85", lw=0)
        axes[-1].axis("off")
    for axes in rows:
        for ax in axes[:-1]:
            ax.set_xlabel("")
    rows[-1][0].set_xlabel("t [s]")
    if near is not None:
        rows[-1][1].set_xlabel("t [s]")
    handles, texts = rows[0][0].get_legend_handles_labels()
    rows[0][-1].legend(handles, texts, loc="upper left", fontsize=8, frameon=False, title="wheel forces")


def plot_sections(
    points, state_names, pairs, path: str | Path, title: str = "", units: dict[str, str] | None = None
) -> Path:
    """Projections of Poincaré-section or stroboscopic points on pairs of states (Figs. 10 and 14).

    ``points`` has one row per point and one column per state of
    ``state_names`` [SI]; each axis is drawn in its state's unit
    (:func:`display_unit`: mm, mrad, mm/s, mrad/s) from ``units`` (state
    name -> SI unit, e.g. :func:`state_units` of a result); without it the
    values are drawn as given, unlabelled.
    """
    return _save(sections_figure(points, state_names, pairs, title=title, units=units), _pyplot(), path)


@_figure_function
def sections_figure(
    points, state_names, pairs, title: str = "", units: dict[str, str] | None = None
):
    """The figure of :func:`plot_sections`: laid out, unsaved (its arguments but ``path``)."""
    plt = _pyplot()
    n = len(pairs)
    cols = min(3, n)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 3.6 * rows), squeeze=False)
    pts = np.asarray(points, dtype=float).reshape(-1, len(state_names))
    for k, (a, b) in enumerate(pairs):
        ax = axes[k // cols, k % cols]
        ia, ib = state_names.index(a), state_names.index(b)
        si = units or {}
        ax.plot(_scaled(pts[:, ia], si.get(a)), _scaled(pts[:, ib], si.get(b)), ".", ms=3)
        ax.set(xlabel=state_label(a, si.get(a)), ylabel=state_label(b, si.get(b)))
        ax.grid(alpha=0.3)
    for k in range(n, rows * cols):
        axes[k // cols, k % cols].axis("off")
    fig.suptitle(title or f"{pts.shape[0]} points")
    return fig


def plot_spectra(results: dict, path: str | Path, name: str = "y_w1", window: float | None = None) -> Path:
    """Amplitude spectra of one DOF on log axes, one curve per labelled result (Fig. 11), in the DOF's plot unit
    (from the first result's model, :func:`state_units`)."""
    return _save(spectra_figure(results, name=name, window=window), _pyplot(), path)


@_figure_function
def spectra_figure(results: dict, name: str = "y_w1", window: float | None = None):
    """The figure of :func:`plot_spectra`: laid out, unsaved (its arguments but ``path``)."""
    from railsim.analysis import spectrum

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    si_unit = next((state_units(res).get(name) for res in results.values()), None)
    for label, res in results.items():
        sel = res.window(window)
        f, a = spectrum(res.t[sel], res.dof(name)[sel])
        ax.loglog(f[1:], _scaled(a[1:], si_unit), lw=0.9, label=label)
    _, unit = display_unit(si_unit)
    ylabel = f"amplitude of {name}" + (f" [{unit}]" if unit else "")
    ax.set(xlabel="frequency [Hz]", ylabel=ylabel, title=f"Spectrum of {name}")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    return fig


def _title(result) -> str:
    speed = result.params.get("V")
    parts = [f"{kmh(speed):.0f} km/h" if speed else "", result.attrs.get("aero", ""), result.attrs.get("contact", "")]
    return ", ".join(p for p in parts if p)


#: Least gap between two tick labels of one axis [px at the figure's dpi].
TICK_GAP_PX = 3.0


def _drawn_tick_labels(axis, minor: bool = False) -> list:
    """The tick labels of ``axis`` that are drawn: visible, with text, their tick inside the view interval."""
    lo, hi = sorted(axis.get_view_interval())
    tol = 1e-9 * max(abs(lo), abs(hi), 1.0)
    out = []
    for lab in axis.get_ticklabels(minor=minor):
        x, y = lab.get_position()
        at = x if axis.axis_name == "x" else y
        if lab.get_visible() and lab.get_text().strip() and lo - tol <= at <= hi + tol:
            out.append(lab)
    return out


def _crowded(labels, renderer, axis_name: str) -> bool:
    """Whether two neighbouring labels (in tick order) come closer than :data:`TICK_GAP_PX` along the axis."""
    boxes = [lab.get_window_extent(renderer) for lab in labels]
    boxes.sort(key=lambda b: b.x0 if axis_name == "x" else b.y0)
    for a, b in zip(boxes, boxes[1:]):
        if axis_name == "x" and b.x0 - a.x1 < TICK_GAP_PX:
            return True
        if axis_name != "x" and b.y0 - a.y1 < TICK_GAP_PX:
            return True
    return False


def declutter_ticks(fig, rounds: int = 6) -> None:
    """Thin out tick labels that touch or overlap, axis by axis, until none do (or ``rounds`` passes).

    A linear axis gets a :class:`~matplotlib.ticker.MaxNLocator` with fewer
    bins than it drew labels and plain numbers (no offset such as
    ``1e-5+1.74e-1``); a log axis a :class:`~matplotlib.ticker.LogLocator`
    with fewer decades labelled, and its minor labels are dropped when they
    crowd. Explicitly placed ticks (a :class:`~matplotlib.ticker.FixedLocator`)
    are left as they are. The figure is laid out again (tight layout) after
    every pass that changed a locator.
    """
    from matplotlib.ticker import FixedLocator, LogLocator, MaxNLocator, NullFormatter, ScalarFormatter

    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            formatter = axis.get_major_formatter()
            if isinstance(formatter, ScalarFormatter) and axis.get_scale() == "linear":
                formatter.set_useOffset(False)
    for _ in range(rounds):
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        changed = False
        for ax in fig.axes:
            for axis in (ax.xaxis, ax.yaxis):
                labels, minor = _drawn_tick_labels(axis), _drawn_tick_labels(axis, minor=True)
                if minor and _crowded(labels + minor, renderer, axis.axis_name):
                    axis.set_minor_formatter(NullFormatter())
                    changed = True
                    continue
                if len(labels) < 3 or not _crowded(labels, renderer, axis.axis_name):
                    continue
                locator = axis.get_major_locator()
                if isinstance(locator, FixedLocator):
                    continue
                n = max(2, int(0.7 * len(labels)))
                if isinstance(locator, LogLocator):
                    axis.set_major_locator(LogLocator(base=10.0, numticks=n))
                else:
                    axis.set_major_locator(MaxNLocator(nbins=n - 1, steps=[1, 2, 2.5, 5, 10]))
                changed = True
        if not changed:
            return
        _layout(fig)


def _layout(fig) -> None:
    """Tight layout below the figure's title (matplotlib's tight layout does not keep the axes off it)."""
    fig.tight_layout()
    sup = fig._suptitle
    if sup is None or not sup.get_text().strip():
        return
    box = sup.get_window_extent(fig.canvas.get_renderer())
    top = (box.y0 - 0.4 * box.height) / fig.bbox.height
    fig.tight_layout(rect=(0.0, 0.0, 1.0, min(1.0, top)))


def _finish(fig) -> None:
    """Lay ``fig`` out (tight layout, then tick labels thinned where they crowd, :func:`declutter_ticks`)."""
    fig.set_dpi(FIGURE_DPI)
    _layout(fig)
    declutter_ticks(fig)
    for place in getattr(fig, "_railsim_after_layout", ()):
        place()
    fig._railsim_finished = True


def _after_layout(fig, place) -> None:
    """Run ``place()`` when ``fig`` is laid out (:func:`_finish`): for text placed by its size on the page."""
    if not hasattr(fig, "_railsim_after_layout"):
        fig._railsim_after_layout = []
    fig._railsim_after_layout.append(place)


#: Distances beyond an arrow's tip [px] and turns from its direction [deg] tried for its label, in this order.
LABEL_RADII_PX = (4.0, 10.0, 18.0, 28.0, 40.0, 55.0)
LABEL_TURNS_DEG = (0.0, 35.0, -35.0, 70.0, -70.0, 110.0, -110.0, 150.0, -150.0, 180.0)


def place_arrow_labels(ax, items, *, fontsize: float = 7.0) -> list:
    """Label the tips of arrows drawn from the origin of ``ax`` so that no two labels overlap.

    Each label goes to the first position (beyond its tip by
    :data:`LABEL_RADII_PX`, turned from the arrow's direction by
    :data:`LABEL_TURNS_DEG`) that lies inside the axes and clear of the
    labels already placed and of the legend; longer arrows are labelled
    first. A label away from its tip is joined to it by a thin leader line;
    one that finds no free place goes just beyond its tip. Tips outside the
    axes' view get no label. Call it once the axes are laid out
    (:func:`_after_layout`): positions are in pixels of the page.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The vector diagram, limits set.
    items : sequence of (complex, str, colour)
        Tip in data units (Re, Im), label, colour.
    fontsize : float
        Label size [pt].

    Returns
    -------
    list of matplotlib.text.Text
        The labels drawn.
    """
    fig = ax.figure
    renderer = fig.canvas.get_renderer()
    ax.apply_aspect()
    frame = ax.get_window_extent(renderer)
    (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
    taken = []
    legend = ax.get_legend()
    if legend is not None:
        taken.append(legend.get_window_extent(renderer))
    origin = ax.transData.transform((0.0, 0.0))
    out = []
    for z, text, colour in sorted(items, key=lambda it: -abs(it[0])):
        if not (x0 <= z.real <= x1 and y0 <= z.imag <= y1):
            continue
        tip = ax.transData.transform((z.real, z.imag))
        d = tip - origin
        heading = float(np.arctan2(d[1], d[0])) if np.hypot(*d) > 1.0 else 0.0
        label = ax.text(0.0, 0.0, text, color=colour, fontsize=fontsize, ha="center", va="center")
        size = label.get_window_extent(renderer)
        w, h = size.width + 2.0, size.height + 2.0
        best = None
        for radius in LABEL_RADII_PX:
            for turn in LABEL_TURNS_DEG:
                a = heading + np.radians(turn)
                u = np.array([np.cos(a), np.sin(a)])
                # the label's centre so that its box starts ``radius`` beyond the tip along u
                reach = radius + 0.5 * min(w / max(abs(u[0]), 1e-9), h / max(abs(u[1]), 1e-9))
                c = tip + reach * u
                box = (c[0] - w / 2, c[1] - h / 2, c[0] + w / 2, c[1] + h / 2)
                inside = box[0] >= frame.x0 and box[2] <= frame.x1 and box[1] >= frame.y0 and box[3] <= frame.y1
                if best is None:
                    best = (c, box, radius)
                if inside and not any(_boxes_meet(box, t) for t in taken):
                    best = (c, box, radius)
                    break
            else:
                continue
            break
        c, box, radius = best
        xy = ax.transData.inverted().transform(c)
        label.set_position((float(xy[0]), float(xy[1])))
        label.set_clip_on(True)
        if radius > LABEL_RADII_PX[1]:
            ax.plot([z.real, xy[0]], [z.imag, xy[1]], "-", color="0.6", lw=0.4, zorder=1)
        taken.append(box)
        out.append(label)
    return out


def _boxes_meet(a, b) -> bool:
    """Whether two boxes, (x0, y0, x1, y1) tuples or matplotlib Bboxes [px], overlap."""
    ax0, ay0, ax1, ay1 = a if isinstance(a, tuple) else (a.x0, a.y0, a.x1, a.y1)
    bx0, by0, bx1, by1 = b if isinstance(b, tuple) else (b.x0, b.y0, b.x1, b.y1)
    return ax0 < bx1 and bx0 < ax1 and ay0 < by1 and by0 < ay1


def _save(fig, plt, path: str | Path) -> Path:
    """Write the figure atomically (a temporary file in the target's directory, renamed) and close it.

    A figure not laid out by its ``*_figure`` function is laid out first (:func:`_finish`).
    """
    from railsim.atomic import atomic_write

    path = Path(path)
    fmt = path.suffix.lstrip(".").lower() or "png"
    try:
        if not getattr(fig, "_railsim_finished", False):
            _finish(fig)
        atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=FIGURE_DPI, format=fmt))
    finally:
        plt.close(fig)
    return path


def plot_stability(
    sweep, path: str | Path, critical=None, max_modes: int = 12, *, smoothed=None, max_hz: float | None = None
) -> Path:
    """Root locus, damping ratios and frequencies versus speed, and the critical mode shape.

    Six panels: (a) the root locus (Re s against Im s / 2π) of the drawn
    modes, zoomed to the least-damped ones (:func:`root_locus_limits`), an
    open circle at the lowest and a filled one at the highest speed; (b) the
    damping ratio −Re s / |s| and (c) the damped frequency against speed;
    (d, e) the critical mode shape as vector diagrams, translations [mm] and
    rotations [mrad] of one eigenvector scaled so that its largest
    translation is 1 mm (so the two panels compare: a rotation of 1 mrad per
    mm), phases relative to that translation; (f) the legend, and below it
    the sweep's note (e.g. where the equilibrium was lost) in small wrapped
    text (the title says only where the sweep stopped). The modes drawn
    are the ``max_modes`` oscillatory tracked modes with the smallest damping
    ratio anywhere in the sweep below ``max_hz``, each in its own colour and labelled by its
    dominant DOFs (:func:`railsim.stability.linear.label_mode`) and its frequency
    where it is least damped. Points of a mode above ``max_hz`` are left out
    of every panel, and real (non-oscillatory) points out of (b) and (c),
    whose damping ratio 1 says nothing; (b) spans the damping ratios drawn up
    to :data:`DAMPING_VIEW_TOP`, zero always in view.

    Parameters
    ----------
    sweep : railsim.stability.linear.EigenSweep
        The sweep over the speed ``V`` [m/s].
    path : path
        The figure to write.
    critical : railsim.stability.linear.CriticalSpeed, optional
        The linear critical speed and its mode (panels d and e; marked in a–c).
    max_modes : int
        Most tracked modes drawn.
    smoothed : railsim.stability.linear.CriticalSpeed or float, optional
        The linear critical speed on the smoothed contact table (or its speed
        [m/s]): a dashed vertical line in (b) and (c), where the least-damped
        mode of the smoothed linearisation crosses zero damping.
    max_hz : float, optional
        Highest damped frequency drawn [Hz]; by default :data:`HUNTING_BAND_HZ`
        (the kinematic and hunting modes).
    """
    fig = stability_figure(sweep, critical=critical, max_modes=max_modes, smoothed=smoothed, max_hz=max_hz)
    return _save(fig, _pyplot(), path)


#: Highest damped frequency drawn in the stability figure [Hz]: the kinematic and hunting modes of a rail vehicle
#: lie below; above are wheelset modes stiffened by the contact and artefacts of contact-geometry jumps.
HUNTING_BAND_HZ = 30.0
#: Highest damping ratio in view in the stability figure's damping panel (the least-damped modes matter).
DAMPING_VIEW_TOP = 0.5
#: Line width of a mode that becomes unstable in the stability figure (the others: 1.1).
UNSTABLE_LINE_WIDTH = 2.4


def _mode_band(max_hz, m: int) -> float | None:
    """Mode ``m``'s band [Hz] of a ``max_hz`` that is one band for all modes (or None) or one per mode."""
    return max_hz.get(m) if isinstance(max_hz, Mapping) else max_hz


def _band(s: np.ndarray, max_hz: float | None, *, oscillatory: bool = False) -> np.ndarray:
    """Mask of the eigenvalues ``s`` [1/s] at or below ``max_hz`` [Hz] (all for None); with ``oscillatory``
    also above :data:`OSCILLATORY_HZ`."""
    f = np.abs(np.asarray(s).imag) / (2 * np.pi)
    keep = np.ones(f.shape, dtype=bool) if max_hz is None else f <= max_hz
    return keep & (f > OSCILLATORY_HZ) if oscillatory else keep


def _masked(values: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """``values`` as floats with NaN where not ``keep`` (matplotlib leaves a gap there)."""
    return np.where(keep, np.asarray(values, dtype=float), np.nan)


@_figure_function
def stability_figure(sweep, critical=None, max_modes: int = 12, *, smoothed=None, max_hz: float | None = None):
    """The figure of :func:`plot_stability`: laid out, unsaved (its arguments but ``path``)."""
    plt = _pyplot()
    band = HUNTING_BAND_HZ if max_hz is None else float(max_hz)
    # a mode that becomes unstable is drawn whatever its frequency (the band hides only damped modes)
    unstable = unstable_modes(sweep)
    modes = list(dict.fromkeys([*unstable, *least_damped_modes(sweep, max_modes, max_hz=band)]))[:max_modes]
    bands = {m: None if m in unstable else band for m in modes}  # each mode's frequency band [Hz]
    colours = distinct_colours(len(modes))
    labels = mode_labels(sweep, modes, max_hz=bands)
    speeds_kmh = kmh(np.asarray(sweep.values, dtype=float))
    fig, axes = plt.subplots(2, 3, figsize=(16, 9.2))
    locus, damping, freq, trans, rot, legend = axes.ravel()
    for m, colour, label in zip(modes, colours, labels, strict=True):
        s = sweep.track(m)
        f = np.abs(s.imag) / (2 * np.pi)
        zeta = -s.real / np.maximum(np.abs(s), 1e-300)
        keep, osc = _band(s, bands[m]), _band(s, bands[m], oscillatory=True)
        re = _masked(s.real, keep)
        lw = UNSTABLE_LINE_WIDTH if m in unstable else 1.1  # a mode that becomes unstable: a thick line
        locus.plot(re, _masked(f, keep), "-", color=colour, lw=lw, label=label)
        locus.plot(re[0], f[0], "o", color=colour, mfc="white", ms=4)
        locus.plot(re[-1], f[-1], "o", color=colour, ms=4)
        damping.plot(speeds_kmh, _masked(zeta, osc), "-", color=colour, lw=lw)
        freq.plot(speeds_kmh, _masked(f, osc), "-", color=colour, lw=lw)
    xlim, ylim = root_locus_limits(sweep, modes, max_hz=bands)
    locus.axvline(0.0, color="k", lw=0.6)
    locus.set(xlim=xlim, ylim=ylim, xlabel="Re s [1/s]", ylabel="Im s / 2π [Hz]")
    locus.set_title(f"(a) root locus, {speeds_kmh[0]:.0f} (○) to {speeds_kmh[-1]:.0f} km/h (●)", fontsize=10)
    damping.axhline(0.0, color="k", lw=0.6)
    damping.set(
        xlabel="speed [km/h]",
        ylabel="damping ratio −Re s / |s| [-]",
        ylim=_damping_limits(sweep, modes, max_hz=bands),
    )
    extra = " and the unstable (thick)" if unstable else ""
    damping.set_title(f"(b) damping ratio, modes up to {band:g} Hz{extra}", fontsize=10)
    freq.set(xlabel="speed [km/h]", ylabel="damped frequency [Hz]", ylim=(0.0, ylim[1]))
    freq.set_title("(c) frequency", fontsize=10)
    for ax in (locus, damping, freq):
        ax.grid(alpha=0.3)
    marks = []
    if critical is not None:
        s_c = critical.point.eigenvalues[0]
        locus.plot(s_c.real, abs(s_c.imag) / (2 * np.pi), "*", color="k", ms=10, label="critical mode")
        marks.append((kmh(critical.speed), ":", f"linear {kmh(critical.speed):.1f} km/h"))
    if smoothed is not None:
        v = kmh(float(getattr(smoothed, "speed", smoothed)))
        marks.append((v, "--", f"smoothed table {v:.1f} km/h"))
    x0, x1 = damping.get_xlim()
    for k, (v, style, text) in enumerate(marks):
        for ax in (damping, freq):
            ax.axvline(v, color="k", ls=style, lw=0.9)
        right = (v - x0) > 0.6 * (x1 - x0)  # the label on the side with room
        damping.annotate(
            text,
            (v, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(-3 if right else 3, -3 - 11 * k),
            textcoords="offset points",
            fontsize=8,
            ha="right" if right else "left",
            va="top",
            bbox={"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.8},
        )
    if critical is not None:
        _mode_shape_panels(trans, rot, critical)
    else:
        trans.axis("off")
        rot.axis("off")
    handles, texts = locus.get_legend_handles_labels()
    legend.axis("off")
    legend.legend(
        handles,
        texts,
        loc="upper center",
        fontsize=8,
        frameon=False,
        title=f"tracked modes up to {band:g} Hz{extra}: dominant DOFs (frequency where least damped)",
        title_fontsize=8,
    )
    note = getattr(sweep, "note", "")
    if note:
        legend.text(
            0.0, 0.0, textwrap.fill(f"note: {note}", 95), transform=legend.transAxes, fontsize=6.5, va="bottom",
            color="0.25",
        )
    fig.suptitle(f"Linear stability versus speed{short_sweep_note(sweep)}")
    return fig


def short_sweep_note(sweep) -> str:
    """Title suffix saying where the sweep stopped (``" (sweep stopped at 620 km/h)"``), empty when it did not."""
    stopped = getattr(sweep, "stopped_at", None)
    if stopped is not None and getattr(sweep, "param", "V") == "V":
        return f" (sweep stopped at {kmh(float(stopped)):.0f} km/h)"
    if stopped is not None:
        return f" (sweep stopped at {sweep.param} = {float(stopped):g})"
    return " (sweep stopped early)" if getattr(sweep, "note", "") else ""


#: Tracked modes whose largest damped frequency stays below this [Hz] are real (non-oscillatory) modes.
OSCILLATORY_HZ = 0.05
#: The root locus is zoomed to the real parts of this many least-damped modes.
ROOT_LOCUS_CORE = 4


def least_damped_modes(sweep, max_modes: int = 12, *, max_hz: float | None = None) -> list[int]:
    """Tracked oscillatory modes (frequency above :data:`OSCILLATORY_HZ` somewhere), least damped first.

    Ranked by their smallest damping ratio −Re s / |s| over the sweep; the
    first ``max_modes``. With ``max_hz`` [Hz] only the points at or below it
    count (a mode with none there is left out). When no mode oscillates, the
    real modes with the largest real part.
    """
    n = sweep.tracks.shape[1]
    tracks = [sweep.track(m) for m in range(n)]
    bands = [_band(tracks[m], max_hz, oscillatory=True) for m in range(n)]
    osc = [m for m in range(n) if bands[m].any()]
    if osc:
        zeta = {m: float(np.min((-tracks[m].real / np.maximum(np.abs(tracks[m]), 1e-300))[bands[m]])) for m in osc}
        return sorted(osc, key=lambda m: zeta[m])[:max_modes]
    return sorted(range(n), key=lambda m: -float(np.max(tracks[m].real)))[:max_modes]


def mode_labels(sweep, modes, *, max_hz=None) -> list[str]:
    """Unique legend labels: the dominant DOFs of each mode (:func:`railsim.stability.linear.label_mode`) and its
    frequency [Hz] and the speed [km/h] where it is least damped (among its points at or below ``max_hz`` [Hz]
    when given and it has any; one band for all modes, or a mapping mode -> band).

    Near-degenerate pairs (e.g. the front and rear bogie versions of one
    mode) get more digits of the frequency until the labels differ, then a
    number.
    """
    from railsim.stability.linear import label_mode

    out: list[str] = []
    for m in modes:
        s = sweep.track(m)
        zeta = -s.real / np.maximum(np.abs(s), 1e-300)
        keep = _band(s, _mode_band(max_hz, m), oscillatory=True)
        i = int(np.argmin(np.where(keep, zeta, np.inf))) if keep.any() else int(np.argmin(zeta))
        text = label_mode(sweep.points[i], int(sweep.tracks[i, m]))
        kind, sep, dofs = text.partition(": ")
        dofs = dofs if sep else text
        f, speed_kmh = abs(s[i].imag) / (2 * np.pi), kmh(float(sweep.values[i]))
        for digits in (2, 3, 4):
            label = f"{dofs} ({f:.{digits}f} Hz at {speed_kmh:.0f} km/h)"
            if label not in out:
                break
        base, k = label, 2
        while label in out:
            label, k = f"{base} #{k}", k + 1
        out.append(label)
    return out


def distinct_colours(n: int) -> list:
    """``n`` different colours: the ten strong ones of tab20 first, then its ten light ones, then evenly spaced
    hues (all different; neighbours in the list are never two shades of one hue)."""
    matplotlib = _matplotlib()

    if n <= 20:
        tab = matplotlib.colormaps["tab20"]
        return [tab(k) for k in (*range(0, 20, 2), *range(1, 20, 2))][:n]
    return [matplotlib.colormaps["hsv"](k / n) for k in range(n)]


def root_locus_limits(
    sweep, modes, core: int = ROOT_LOCUS_CORE, *, max_hz=None
) -> tuple[tuple[float, float], tuple[float, float]]:
    """Axis limits of the root locus: (Re s [1/s], Im s / 2π [Hz]).

    The real axis spans the real parts over the sweep of the first ``core``
    of ``modes`` (the least damped), [lo, hi] with hi ≥ 0, widened by its
    width w = hi − lo to [lo − w, hi + w/4]; more damped parts of the other
    modes run off the left edge. The imaginary axis spans 0 to 1.1 times the
    largest frequency of ``modes``. With ``max_hz`` [Hz] (one band, or a
    mapping mode -> band) only the points at or below it count.
    """
    if not modes:
        return (-1.0, 1.0), (0.0, 1.0)
    tracks = [np.asarray(sweep.track(m)) for m in modes]
    tracks = [s[_band(s, _mode_band(max_hz, m))] for m, s in zip(modes, tracks, strict=True)]
    re = np.concatenate([s.real for s in tracks[:core]] + [np.zeros(0)])
    if re.size == 0:
        return (-1.0, 1.0), (0.0, 1.0)
    lo, hi = float(np.min(re)), max(float(np.max(re)), 0.0)
    width = max(hi - lo, 1e-6 * max(abs(lo), 1.0), 1e-12)
    f_top = max((float(np.max(np.abs(s.imag))) for s in tracks if s.size), default=0.0) / (2 * np.pi)
    return (lo - width, hi + 0.25 * width), (0.0, 1.1 * f_top if f_top > 0 else 1.0)


def unstable_modes(sweep) -> list[int]:
    """Tracked modes whose real part reaches 0 somewhere in the sweep, the largest real part first."""
    n = sweep.tracks.shape[1]
    peaks = {m: float(np.max(np.asarray(sweep.track(m)).real)) for m in range(n)}
    return sorted((m for m in range(n) if peaks[m] >= 0.0), key=lambda m: -peaks[m])


def _damping_limits(sweep, modes, *, max_hz=None) -> tuple[float, float]:
    """Damping ratios of ``modes`` (their oscillatory points at or below ``max_hz`` [Hz]: one band, or a mapping
    mode -> band) with a margin, up to :data:`DAMPING_VIEW_TOP`, 0 always in view."""
    z = [np.zeros(0)]
    for m in modes:
        s = np.asarray(sweep.track(m))
        keep = _band(s, _mode_band(max_hz, m), oscillatory=True)
        z.append((-s.real / np.maximum(np.abs(s), 1e-300))[keep])
    zeta = np.concatenate(z)
    if zeta.size == 0:
        return -0.1, 1.0
    lo, hi = min(float(np.min(zeta)), 0.0), min(max(float(np.max(zeta)), 0.0), DAMPING_VIEW_TOP)
    pad = 0.08 * max(hi - lo, 1e-3)
    return lo - pad, min(hi + pad, 1.08 * DAMPING_VIEW_TOP)


def critical_shape(point, k: int = 0) -> dict[str, complex]:
    """Position DOFs of mode ``k`` of ``point`` in plot units, scaled so that the largest translation is 1 mm.

    Translations (SI unit m) in mm and rotations (rad) in mrad, one complex
    amplitude each, all of one eigenvector multiplied by one factor (so
    ratios between translations and rotations are physical), phases relative
    to the largest translation. Only position states are drawn (their kinds
    and units are the point's, from the model's state roles): velocities and
    damper states are left out.
    """
    rows = [i for i in range(len(point.states)) if _position_unit(point, i) in ("m", "rad")]
    names = [point.states[i] for i in rows]
    v = np.asarray(point.vectors[:, k])
    comp = np.array([v[i] for i in rows])
    trans = np.array([_position_unit(point, i) == "m" for i in rows], dtype=bool)
    pool = comp[trans] if trans.any() else comp
    ref = pool[int(np.argmax(np.abs(pool)))]
    if ref == 0:
        return {n: 0j for n in names}
    # ref -> 1 mm (or 1 mrad without translations); the same factor for every DOF
    return {n: complex(c / ref) for n, c in zip(names, comp, strict=True)}


def _position_unit(point, i: int) -> str:
    """SI unit of row ``i`` of an eigen-point when it is a position state ("" otherwise or when unknown)."""
    kinds, units = list(getattr(point, "kinds", [])), list(getattr(point, "units", []))
    if len(kinds) != len(point.states) or len(units) != len(point.states) or kinds[i] != "position":
        return ""
    return units[i]


def _mode_shape_panels(trans_ax, rot_ax, critical) -> None:
    """Vector diagrams of the critical mode: translations [mm] and rotations [mrad], one scale."""
    point = critical.point
    shape = critical_shape(point, 0)
    si = dict(zip(point.states, point.units))
    title = f"at {kmh(critical.speed):.1f} km/h, {critical.frequency_hz:.2f} Hz"
    for ax, kind, unit, letter in ((trans_ax, "m", "mm", "d"), (rot_ax, "rad", "mrad", "e")):
        items = [(n, z) for n, z in shape.items() if si.get(n) == kind]
        top = max((abs(z) for _, z in items), default=0.0)
        lim = 1.2 * (top or 1.0)
        drawn = [(z, n, "k") for n, z in items if abs(z) >= 0.02 * top]
        for z, _n, _c in drawn:
            ax.annotate("", xy=(z.real, z.imag), xytext=(0, 0), arrowprops={"arrowstyle": "->", "lw": 0.8})
        _after_layout(ax.figure, functools.partial(place_arrow_labels, ax, drawn))
        ax.axhline(0.0, color="0.6", lw=0.5)
        ax.axvline(0.0, color="0.6", lw=0.5)
        ax.set(xlim=(-lim, lim), ylim=(-lim, lim), aspect="equal", xlabel=f"Re [{unit}]", ylabel=f"Im [{unit}]")
        what = "translations" if kind == "m" else "rotations"
        ax.set_title(f"({letter}) critical mode, {what} {title}\n(largest translation 1 mm)", fontsize=9)
        ax.grid(alpha=0.3)


#: Panel titles of the bifurcation diagram (paper, Fig. 8) by body kind (:data:`railsim.model.state_roles.BODY_KINDS`).
_PANEL_TITLES = {"wheelset": "wheelsets", "frame": "frames", "car_body": "car body"}


def bifurcation_panels(states) -> tuple[tuple[str, tuple[str, ...]], ...]:
    """Panels of the bifurcation diagrams (paper, Fig. 8): (title, lateral displacements) of the wheelsets,
    the frames and the car body, from the state roles of ``states`` (a model, a result or
    :class:`railsim.model.state_roles.StateRoles`); kinds without bodies are left out."""
    roles = state_roles(states)
    panels = ((title, roles.lateral(kind)) for kind, title in _PANEL_TITLES.items())
    return tuple((title, dofs) for title, dofs in panels if dofs)


def branch_curves(path=None, shoot=None, label: str = "") -> list[dict]:
    """Curves of :func:`plot_bifurcation` for one hunting branch: the cycles reached by simulation
    (``railsim.stability.critical.CriticalSpeedResult`` of path following) as markers, the continued orbits (of
    shooting) as lines; the amplitudes of every lateral DOF the cycles carry."""
    out = []
    for result, kind in ((path, "simulation"), (shoot, "orbit")):
        if result is None or not result.branch:
            continue
        pts = sorted(result.branch, key=lambda s: s.speed) if kind == "simulation" else result.branch
        out.append(
            {
                "label": f"{label} ({kind})",
                "kind": kind,
                "speed": [s.speed for s in pts],
                "amplitudes": {n: [s.amplitudes[n] for s in pts] for n in pts[0].amplitudes},
                "stable": [s.stable for s in pts],
            }
        )
    return out


def plot_bifurcation(
    curves,
    path: str | Path,
    *,
    states,
    equilibrium=None,
    marks=(),
    title: str = "",
    message: str | None = None,
    speed_range: tuple[float, float] | None = None,
) -> Path:
    """Lateral amplitudes versus speed, stable parts solid and unstable parts dashed (paper, Fig. 8).

    Parameters
    ----------
    curves : sequence of dict
        Each with ``label``, ``speed`` [m/s] (array), ``amplitudes`` (DOF name
        -> array [m]), ``stable`` (bool array) and ``kind``: ``orbit`` (a
        continued branch, drawn as lines) or ``simulation`` (cycles reached
        by simulation, drawn as markers).
    path : path
        The PNG to write.
    states : model, result or StateRoles
        Whose lateral DOFs the amplitudes are: one panel per body kind
        (:func:`bifurcation_panels`), each in its DOFs' unit.
    equilibrium : (speed, stable) arrays, optional
        The equilibrium (amplitude 0), solid where linearly stable.
    marks : sequence of (speed [m/s], label)
        Vertical lines, e.g. the nonlinear critical speed.
    message : str, optional
        Written across the panels, e.g. why there are no curves (no figure is empty without a word); without
        curves and message, "no limit cycle found in A–B km/h" (``speed_range``).
    speed_range : (float, float), optional
        The speeds searched or swept [m/s]: the speed axis spans at least them
        (a figure without curves shows the range that was searched).

    Each panel's legend (its DOFs; in the first also the line styles) sits
    below the panel, off the data and the marks' labels.
    """
    fig = bifurcation_figure(
        curves,
        states=states,
        equilibrium=equilibrium,
        marks=marks,
        title=title,
        message=message,
        speed_range=speed_range,
    )
    return _save(fig, _pyplot(), path)


@_figure_function
def bifurcation_figure(
    curves,
    *,
    states,
    equilibrium=None,
    marks=(),
    title: str = "",
    message: str | None = None,
    speed_range: tuple[float, float] | None = None,
):
    """The figure of :func:`plot_bifurcation`: laid out, unsaved (its arguments but ``path``)."""
    plt = _pyplot()
    si = state_roles(states).units
    panels = bifurcation_panels(states)
    fig, axes = plt.subplots(1, len(panels), figsize=(5 * len(panels), 4.4), sharex=True, squeeze=False)
    axes = axes[0]
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, (panel, dofs) in zip(axes, panels, strict=True):
        for k, dof in enumerate(dofs):
            c = colours[k % len(colours)]
            for curve in curves:
                v = kmh(np.asarray(curve["speed"]))
                a = _scaled(curve["amplitudes"][dof], si.get(dof))
                st = np.asarray(curve["stable"], dtype=bool)
                if curve.get("kind") == "simulation":
                    ax.plot(v, a, "o", ms=3.5, color=c, mfc="none")
                    continue
                # consecutive runs of equal stability, joined at their ends
                start = 0
                for i in range(1, len(v) + 1):
                    if i == len(v) or st[i] != st[start]:
                        seg = slice(start, min(i + 1, len(v)))
                        ax.plot(v[seg], a[seg], "-" if st[start] else "--", color=c, lw=1.3)
                        start = i
            ax.plot([], [], "-", color=c, label=dof)
        if equilibrium is not None:
            v_eq, st_eq = kmh(np.asarray(equilibrium[0])), np.asarray(equilibrium[1], dtype=bool)
            ax.plot(np.where(st_eq, v_eq, np.nan), np.zeros_like(v_eq), "k-", lw=1.0)
            ax.plot(np.where(~st_eq, v_eq, np.nan), np.zeros_like(v_eq), "k--", lw=1.0)
        ax.set_ylim(bottom=0.0)
        if speed_range is not None:
            lo, hi = sorted(kmh(np.asarray(speed_range, dtype=float)))
            x0, x1 = ax.get_xlim() if (curves or equilibrium is not None) else (lo, hi)
            pad = 0.02 * (hi - lo)
            ax.set_xlim(min(x0, lo - pad), max(x1, hi + pad))
        x0, x1 = ax.get_xlim()
        for k, (speed, label) in enumerate(sorted(marks, key=lambda m: m[0])):  # labels one below the other
            v = kmh(speed)
            right = (v - x0) > 0.7 * (x1 - x0)  # the label on the side with room
            ax.axvline(v, color="0.5", lw=0.8, ls=":")
            ax.annotate(
                label,
                (v, 1.0),
                xycoords=("data", "axes fraction"),
                xytext=(-2 if right else 2, -3 - 10 * k),
                textcoords="offset points",
                fontsize=7,
                va="top",
                ha="right" if right else "left",
                color="0.3",
            )
        if message or not curves:
            if message is None and speed_range is not None:
                message = f"no limit cycle found in {lo:.0f}–{hi:.0f} km/h"
            ax.text(0.5, 0.5, message or "no hunting branch", transform=ax.transAxes, ha="center", va="center",
                    fontsize=9, color="0.3", wrap=True)
        ax.set(xlabel="speed [km/h]", ylabel=f"lateral amplitude [{display_unit(si.get(dofs[0]))[1]}]", title=panel)
        ax.grid(alpha=0.3)
    axes[0].plot([], [], "k-", label="stable")
    axes[0].plot([], [], "k--", label="unstable")
    axes[0].plot([], [], "ko", mfc="none", ms=3.5, label="simulation")
    for ax in axes:
        handles, texts = ax.get_legend_handles_labels()
        ax.legend(
            handles, texts, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.17), ncol=min(4, len(texts)),
            frameon=False,
        )
    fig.suptitle(title or "Hunting amplitudes versus speed")
    return fig


def plot_combination_spectrum(
    t,
    signal,
    peaks,
    path: str | Path,
    *,
    title: str = "",
    reference=None,
    si_unit: str | None = None,
    name: str = "",
) -> Path:
    """Amplitude spectrum on log–log axes with its combination peaks labelled (paper, Figs. 11 and 23).

    The peaks are marked at their frequency and amplitude; their labels
    (p·f_u + q·f_a, or the frequency when unmatched) sit in rows along the
    top, joined to their peaks by leader lines, the largest peaks first, each
    in the highest row where it overlaps no other label; a label that finds
    no free row is left out (its peak stays marked, and a note in the
    corner counts them).

    Parameters
    ----------
    t, signal : array_like
        Uniform sample times [s] and samples [SI unit ``si_unit``].
    peaks : sequence of railsim.analysis.CombinationPeak
        Rows of :func:`railsim.analysis.combination_peaks` (amplitudes [SI]).
    path : path
        The PNG to write.
    title : str
        The axes' title.
    reference : (t, signal, label), optional
        A second spectrum drawn in grey, e.g. the steady-load case (same unit).
    si_unit : str, optional
        The signal's SI unit (``m``, ``rad``, ...): drawn in its plot unit
        (:func:`display_unit`: mm, mrad); without it the axis says the signal's unit is unknown.
    name : str
        What the signal is, for the axis label (e.g. ``y_w1``).
    """
    fig = combination_spectrum_figure(
        t, signal, peaks, title=title, reference=reference, si_unit=si_unit, name=name
    )
    return _save(fig, _pyplot(), path)


#: Rows of the peak labels of the combination spectrum (axes fraction of their top edges), highest first.
PEAK_LABEL_ROWS = (0.97, 0.91, 0.85, 0.79, 0.73)


@_figure_function
def combination_spectrum_figure(
    t, signal, peaks, *, title: str = "", reference=None, si_unit: str | None = None, name: str = ""
):
    """The figure of :func:`plot_combination_spectrum`: laid out, unsaved (its arguments but ``path``)."""
    from railsim.analysis import spectrum

    plt = _pyplot()
    factor, unit = display_unit(si_unit)
    fig, ax = plt.subplots(figsize=(8, 4.8))
    curves = [] if reference is None else [(reference[0], reference[1], reference[2], "0.55")]  # underneath
    curves.append((t, signal, "unsteady load" if reference is not None else None, "C0"))
    for tt, yy, label, colour in curves:
        f, a = spectrum(np.asarray(tt), factor * np.asarray(yy, dtype=float))
        ok = (f > 0) & (a > 0)
        ax.loglog(f[ok], a[ok], lw=0.8, color=colour, label=label)
    marks = [(pk.frequency, factor * pk.amplitude, pk) for pk in peaks]
    lo, hi = ax.get_ylim()
    top = max([hi] + [a for _, a, _ in marks])
    ax.set_ylim(lo, lo * (top / lo) ** (1 / 0.72))  # the top 28 % for the labels
    for f, a, _ in marks:
        ax.plot(f, a, "v", color="C3", ms=4, zorder=3)
    what = f"amplitude of {name}" if name else "amplitude"
    ylabel = f"{what} [{unit}]" if unit else f"{what} [unit of the signal]"
    ax.set(xlabel="frequency [Hz]", ylabel=ylabel, title=title or "Spectrum and combination frequencies")
    ax.grid(alpha=0.3, which="both")
    if reference is not None:
        ax.legend(fontsize=8, loc="center left")
    _after_layout(fig, functools.partial(_label_peaks, ax, marks))
    return fig


#: Horizontal shifts of a peak label from its peak tried in each row, in label widths (0: centred on it).
PEAK_LABEL_SHIFTS = (0.0, 0.6, -0.6, 1.2, -1.2)


def _label_peaks(ax, marks) -> None:
    """Peak labels of :func:`plot_combination_spectrum`: in :data:`PEAK_LABEL_ROWS`, centred on the peak or
    shifted aside (:data:`PEAK_LABEL_SHIFTS`), none overlapping another label or crossing a leader line."""
    from matplotlib.text import Text

    fig = ax.figure
    renderer = fig.canvas.get_renderer()
    frame = ax.get_window_extent(renderer)
    to_pt = 72.0 / fig.dpi
    boxes, leaders = [], []
    legend = ax.get_legend()
    if legend is not None:
        boxes.append(legend.get_window_extent(renderer))
    left_out = 0
    for f, a, pk in sorted(marks, key=lambda m: -m[1]):
        text = pk.label if pk.p is not None else f"{f:.2f} Hz"
        peak = ax.transData.transform((f, a))
        probe = ax.text(0.0, 0.0, text, fontsize=7, transform=None)
        size = Text.get_window_extent(probe, renderer)
        probe.remove()
        w, h = size.width + 3.0, size.height + 2.0
        chosen = None
        for row in PEAK_LABEL_ROWS:
            top = frame.y0 + row * frame.height
            for shift in PEAK_LABEL_SHIFTS:
                cx = peak[0] + shift * w
                box = (cx - w / 2, top - h, cx + w / 2, top)
                leader = ((cx, top - h), (peak[0], peak[1]))
                if box[0] < frame.x0 or box[2] > frame.x1 or peak[1] > box[1]:
                    continue
                blocked = any(_boxes_meet(box, b) or _segment_meets_box(leader, b) for b in boxes) or any(
                    _segment_meets_box(s, box) or _segments_cross(leader, s) for s in leaders
                )
                if blocked:
                    continue
                chosen = (cx, top, box, leader)
                break
            if chosen is not None:
                break
        if chosen is None:
            left_out += 1
            continue
        cx, top, box, leader = chosen
        ax.annotate(
            text,
            (f, a),
            xytext=((cx - peak[0]) * to_pt, (top - peak[1]) * to_pt),
            textcoords="offset points",
            fontsize=7,
            ha="center",
            va="top",
            arrowprops={"arrowstyle": "-", "lw": 0.4, "color": "0.5", "shrinkA": 0, "shrinkB": 4},
        )
        boxes.append(box)
        leaders.append(leader)
    if left_out:
        ax.text(0.99, 0.02, f"{left_out} peak{'s' if left_out > 1 else ''} marked but not labelled (no room)",
                transform=ax.transAxes, ha="right", va="bottom", fontsize=7, color="0.4")


def _segment_meets_box(segment, box) -> bool:
    """Whether the segment ((x0, y0), (x1, y1)) [px] passes through the box (x0, y0, x1, y1) or a Bbox
    (Liang–Barsky clipping)."""
    bx0, by0, bx1, by1 = box if isinstance(box, tuple) else (box.x0, box.y0, box.x1, box.y1)
    (x0, y0), (x1, y1) = segment
    dx, dy = x1 - x0, y1 - y0
    lo, hi = 0.0, 1.0
    for p, q in ((-dx, x0 - bx0), (dx, bx1 - x0), (-dy, y0 - by0), (dy, by1 - y0)):
        if p == 0.0:
            if q < 0.0:
                return False
            continue
        r = q / p
        if p < 0.0:
            lo = max(lo, r)
        else:
            hi = min(hi, r)
        if lo > hi:
            return False
    return hi - lo > 1e-9


def _segments_cross(a, b) -> bool:
    """Whether two segments ((x0, y0), (x1, y1)) [px] cross (touching ends do not count)."""
    (p1, p2), (p3, p4) = np.asarray(a, dtype=float), np.asarray(b, dtype=float)

    def side(o, p, q) -> float:
        return float((p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0]))

    d1, d2, d3, d4 = side(p3, p4, p1), side(p3, p4, p2), side(p1, p2, p3), side(p1, p2, p4)
    return d1 * d2 < 0.0 and d3 * d4 < 0.0


#: Colours of the vibration forms whose label ends in these names (the paper's Figs. 17–20: f_s red, f_u black,
#: f_a blue); other forms take ``FORM_COLOURS`` in turn.
FORM_LABEL_COLOURS = {"f_s": "C3", "f_u": "k", "f_a": "C0"}
FORM_COLOURS = ("C2", "C1", "C4", "C5", "C6", "C8", "C9")


def _form_colours(labels) -> list[str]:
    out, k = [], 0
    for label in labels:
        key = next((n for n in FORM_LABEL_COLOURS if str(label).endswith(n)), None)
        if key is not None and FORM_LABEL_COLOURS[key] not in out:
            out.append(FORM_LABEL_COLOURS[key])
        else:
            out.append(FORM_COLOURS[k % len(FORM_COLOURS)])
            k += 1
    return out


def _plot_ready_forms(forms: dict, reference_translation, reference_rotation, reference_phase) -> dict:
    """Raw forms normalised as in Figs. 17 and 19: by the first form's reference amplitudes, each form's phases
    relative to its own reference DOF (forms from different runs or frequencies share no time origin)."""
    first = next(iter(forms.values()))
    scale_t = scale_r = None
    if first.normalisation is None:
        scale_t = first.amplitude_of(reference_translation) if (~first.rotation).any() else 1.0
        scale_r = first.amplitude_of(reference_rotation) if first.rotation.any() else 1.0
    out = {}
    for label, form in forms.items():
        if form.normalisation is not None:
            out[label] = form
        else:
            if scale_t is None:
                raise InputError("give either all forms as measured or all normalised")
            out[label] = form.normalised(float(scale_t), float(scale_r), reference_phase)
    return out


def plot_vibration_forms(
    forms: dict,
    path: str | Path,
    *,
    title: str = "",
    reference_translation: str = "y_w1",
    reference_rotation: str = "psi_w1",
    reference_phase: str = "y_w1",
    zoom: float | None = None,
) -> Path:
    """Vector diagrams of vibration forms (paper, Figs. 17 and 19): each DOF an arrow A·e^{iα}, numbered.

    Two complex-plane panels, translational DOFs (1–7) and rotational DOFs
    (8–17); one colour per form; the numbers at the arrow tips are placed
    clear of each other and of the legend (:func:`place_arrow_labels`). Forms as measured are normalised like the
    paper's: amplitudes by the first form's ``reference_translation`` (y_w1)
    and ``reference_rotation`` (ψ_w1) amplitudes, so that arrow lengths
    compare between forms, and each form's phases relative to its own
    ``reference_phase`` DOF (y_w1, drawn along the positive real axis).
    Normalised forms (:meth:`railsim.analysis.VibrationForm.normalised`) are
    drawn as given.

    Parameters
    ----------
    forms : dict
        Label -> :class:`railsim.analysis.VibrationForm`.
    path : path
        The PNG to write.
    zoom : float, optional
        Add a panel per group enlarged this many times about the origin
        (the paper's Fig. 19b and d: 10 and 5).
    """
    fig = vibration_forms_figure(
        forms,
        title=title,
        reference_translation=reference_translation,
        reference_rotation=reference_rotation,
        reference_phase=reference_phase,
        zoom=zoom,
    )
    return _save(fig, _pyplot(), path)


@_figure_function
def vibration_forms_figure(
    forms: dict,
    *,
    title: str = "",
    reference_translation: str = "y_w1",
    reference_rotation: str = "psi_w1",
    reference_phase: str = "y_w1",
    zoom: float | None = None,
):
    """The figure of :func:`plot_vibration_forms`: laid out, unsaved (its arguments but ``path``)."""
    plt = _pyplot()
    ready = _plot_ready_forms(forms, reference_translation, reference_rotation, reference_phase)
    groups = [("translational DOFs", False), ("rotational DOFs", True)]
    panels = [(name, rot, 1.0) for name, rot in groups]
    if zoom:
        panels = [p for name, rot in groups for p in ((name, rot, 1.0), (f"{name} ×{zoom:g}", rot, float(zoom)))]
    fig, axes = plt.subplots(1, len(panels), figsize=(5.0 * len(panels), 5.2), squeeze=False)
    colours = _form_colours(ready)
    for ax, (name, rot, mag) in zip(axes[0], panels):
        top = max(float(np.max(np.abs(f.complex[f.rotation == rot]), initial=0.0)) for f in ready.values())
        lim = 1.15 * (top or 1.0) / mag
        tips: list[tuple[complex, str, object]] = []
        for colour, (label, form) in zip(colours, ready.items()):
            sel = np.flatnonzero(form.rotation == rot)
            z = form.complex[sel]
            # quiver arrows are clipped to the axes (the enlarged panels cut the long ones)
            ax.quiver(
                np.zeros(z.size),
                np.zeros(z.size),
                z.real,
                z.imag,
                color=colour,
                angles="xy",
                scale_units="xy",
                scale=1.0,
                width=0.004,
                headwidth=4.0,
                headlength=5.0,
                headaxislength=4.5,
            )
            for j, zi in zip(sel, z):
                num = form.numbers[j]
                tips.append((complex(zi), str(num) if num is not None else form.names[j], colour))
            ax.plot([], [], "-", color=colour, label=f"{label} ({form.frequency:.3f} Hz)")
        ax.set(xlim=(-lim, lim), ylim=(-lim, lim), aspect="equal", title=name)
        ax.set(xlabel=r"Re $A\,e^{i\alpha}$, normalised [-]", ylabel=r"Im $A\,e^{i\alpha}$, normalised [-]")
        ax.axhline(0.0, color="0.6", lw=0.5)
        ax.axvline(0.0, color="0.6", lw=0.5)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower left")
        _after_layout(fig, functools.partial(place_arrow_labels, ax, tips))
    fig.suptitle(title or "Vibration forms (vector diagrams)")
    return fig


def plot_normalised_forms(forms: dict, path: str | Path, *, title: str = "") -> Path:
    """Normalised amplitude and phase of each DOF by its number (paper, Figs. 18 and 20).

    Each form as measured is normalised as in the paper
    (:meth:`railsim.analysis.VibrationForm.normalised` with its defaults):
    translations by the largest translation, rotations by the largest
    rotation, phases relative to the largest translation; normalised forms
    are drawn as given. Bars: normalised amplitude (left axis); markers:
    phase [deg] (right axis, −180° to 180°); one colour per form (as in
    :func:`plot_vibration_forms`); panels for
    the translational and the rotational DOFs.

    Parameters
    ----------
    forms : dict
        Label -> :class:`railsim.analysis.VibrationForm`.
    path : path
        The PNG to write.
    """
    return _save(normalised_forms_figure(forms, title=title), _pyplot(), path)


@_figure_function
def normalised_forms_figure(forms: dict, *, title: str = ""):
    """The figure of :func:`plot_normalised_forms`: laid out, unsaved (its arguments but ``path``)."""
    plt = _pyplot()
    ready = {k: (f if f.normalisation is not None else f.normalised()) for k, f in forms.items()}
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.6), gridspec_kw={"width_ratios": [7, 10]})
    n = max(len(ready), 1)
    width = 0.8 / n
    for ax, (name, rot) in zip(axes, (("translational DOFs", False), ("rotational DOFs", True))):
        twin = ax.twinx()
        ticks: dict[float, str] = {}
        for k, (colour, (label, form)) in enumerate(zip(_form_colours(ready), ready.items())):
            sel = np.flatnonzero(form.rotation == rot)
            x = np.array([form.numbers[j] if form.numbers[j] is not None else j + 1 for j in sel], dtype=float)
            for xi, j in zip(x, sel):
                ticks[xi] = str(int(xi)) if form.numbers[j] is not None else form.names[j]
            offset = (k - (n - 1) / 2) * width
            ax.bar(x + offset, form.amplitude[sel], width=width, color=colour, alpha=0.55, label=f"{label} amplitude")
            twin.plot(x + offset, form.phase_deg[sel], "o--", color=colour, ms=4, lw=0.6, label=f"{label} phase")
        ax.set_xticks(sorted(ticks), [ticks[v] for v in sorted(ticks)])
        ax.set(xlabel="DOF number", ylabel="normalised amplitude [-]", title=name, ylim=(0.0, 1.15))
        twin.set(ylabel="phase [deg]", ylim=(-200.0, 200.0), yticks=[-180, -90, 0, 90, 180])
        ax.grid(alpha=0.3)
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = twin.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, fontsize=6, loc="upper right")
    fig.suptitle(title or "Normalised vibration forms")
    return fig


def body_sections(states) -> tuple[tuple[str, str], ...]:
    """The panels of :func:`plot_body_sections`: (lateral displacement state, title) of every body.

    From the state roles of ``states`` (a model, a result or
    :class:`railsim.model.state_roles.StateRoles`), in state order: "wheelset k",
    the frames ("front frame" and "rear frame" when there are two, else
    "frame k") and "car body" (numbered when there are several).
    """
    roles = state_roles(states)
    out = []
    for kind in ("wheelset", "frame", "car_body"):
        bodies = roles.bodies(kind)
        for k, body in enumerate(bodies, start=1):
            lateral = roles.positions("y", body=body)
            if not lateral:
                continue
            if kind == "frame" and len(bodies) == 2:
                title = ("front frame", "rear frame")[k - 1]
            elif kind == "car_body" and len(bodies) == 1:
                title = "car body"
            else:
                title = f"{kind.replace('_', ' ')} {k}"
            out.append((lateral[0], title))
    return tuple(out)


def plot_body_sections(
    result, period: float, path: str | Path, *, t_start: float | None = None, title: str = ""
) -> Path:
    """Stroboscopic map of each body projected on its own (y, ẏ) plane (paper, Sect. 3.2, Figs. 13, 14 and 22).

    One panel per body (:func:`body_sections`; seven for the paper's
    vehicle: the four wheelsets, the two frames and the car body) — each
    the states sampled every ``period`` seconds
    (:meth:`railsim.running.simulate.SimulationResult.stroboscopic`), lateral
    displacement y [mm] against lateral velocity ẏ [mm/s] (the title says so
    when there are fewer than :data:`MIN_MAP_POINTS`). A quasi-periodic
    response fills a closed curve, a periodic one (period a multiple of
    ``period``) gives isolated points.

    Parameters
    ----------
    result : SimulationResult
        A run of the vehicle (its bodies, lateral displacements and their
        velocities from its model's state roles; a missing velocity is
        differentiated from the displacement).
    period : float
        Sampling period [s], e.g. 1/f_a.
    path : path
        The PNG to write.
    t_start : float, optional
        First sample time [s]; by default the middle of the run (the first
        half is taken as transient).
    """
    return _save(body_sections_figure(result, period, t_start=t_start, title=title), _pyplot(), path)


@_figure_function
def body_sections_figure(
    result, period: float, *, t_start: float | None = None, title: str = ""
):
    """The figure of :func:`plot_body_sections`: laid out, unsaved (its arguments but ``path``)."""
    plt = _pyplot()
    if t_start is None:
        t_start = result.t[0] + 0.5 * (result.t[-1] - result.t[0])
    ts, xs = result.stroboscopic(period, t_start)
    roles = state_roles(result)
    sections = body_sections(roles)
    rows = max(1, -(-len(sections) // 4))
    fig, axes = plt.subplots(rows, 4, figsize=(16, 3.7 * rows), squeeze=False)
    flat = axes.ravel()
    si = roles.units
    for ax, (name, body) in zip(flat, sections):
        y = _scaled(xs[:, result.state_names.index(name)], si.get(name))
        vname = roles.velocity_of(name)
        if vname is not None:
            v, vlabel = (
                _scaled(xs[:, result.state_names.index(vname)], si.get(vname)),
                state_label(vname, si.get(vname)),
            )
        else:
            rate = np.interp(ts, result.t, np.gradient(result.dof(name), result.t))
            v, vlabel = _scaled(rate, si.get(name)), _rate_label(name, si.get(name))
        ax.plot(y, v, ".", ms=3, color="k")
        ax.set(xlabel=state_label(name, si.get(name)), ylabel=vlabel, title=body)
        ax.grid(alpha=0.3)
    for ax in flat[len(sections) :]:
        ax.axis("off")
    fig.suptitle(
        title or f"Stroboscopic map every {period:g} s ({ts.size} points from t = {t_start:g} s){short_note(ts.size)}"
    )
    return fig


def short_note(n: int, minimum: int = MIN_MAP_POINTS) -> str:
    """Title suffix for a section or map of ``n`` points: empty from ``minimum`` points on."""
    return f" — fewer than {minimum} points: simulate longer" if n < minimum else ""


def plot_lyapunov_convergence(lengths, estimates, path: str | Path, *, title: str = "", reference=None) -> Path:
    """Lyapunov exponents estimated from a time series versus the series length (paper, Fig. 15).

    Parameters
    ----------
    lengths : array_like
        Series lengths [s], shape (n,) (log x axis).
    estimates : array_like
        Estimated exponents [1/s], shape (n, k), largest first (one line per exponent).
    path : path
        The PNG to write.
    title : str
        Figure title.
    reference : sequence of float, optional
        Reference exponents [1/s] (e.g. the equation-based spectrum), drawn
        as labelled horizontal lines in the colour of the same exponent.
    """
    return _save(lyapunov_convergence_figure(lengths, estimates, title=title, reference=reference), _pyplot(), path)


@_figure_function
def lyapunov_convergence_figure(lengths, estimates, *, title: str = "", reference=None):
    """The figure of :func:`plot_lyapunov_convergence`: laid out, unsaved (its arguments but ``path``)."""
    plt = _pyplot()
    lengths = np.asarray(lengths, dtype=float)
    est = np.asarray(estimates, dtype=float).reshape(lengths.size, -1)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for j in range(est.shape[1]):
        c = colours[j % len(colours)]
        ax.semilogx(lengths, est[:, j], "o-", color=c, ms=4, lw=1.2, label=f"λ{j + 1} (time series)")
    if reference is not None:
        for j, value in enumerate(np.atleast_1d(np.asarray(reference, dtype=float))):
            c = colours[j % len(colours)]
            ax.axhline(value, color=c, ls="--", lw=0.9, label=f"λ{j + 1} = {value:.4g} 1/s (equations)")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set(xlabel="length of the series [s]", ylabel="Lyapunov exponent [1/s]")
    ax.set_title(title or "Lyapunov exponents from the time series versus its length")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    return fig


def plot_stroboscopic_speeds(speeds, strobes, path: str | Path, *, states, marks=(), title: str = "") -> Path:
    """Stroboscopic samples of the lateral DOFs against speed (unsteady loads, with the paper's Fig. 24).

    Parameters
    ----------
    speeds : sequence of float
        Speeds [m/s].
    strobes : sequence of numpy.ndarray
        Per speed the samples x(k/f_a) of the lateral DOFs
        (:func:`railsim.model.state_roles.lateral_displacements` of ``states``, in
        that order) [m], shape (K, 7) for the paper's vehicle: one point
        below the unsteady critical speed, a spread (the closed curve) above it.
    path : path
        The PNG to write.
    states : model, result or StateRoles
        Whose lateral DOFs the columns are (one panel per body kind, :func:`bifurcation_panels`).
    marks : sequence of (speed [m/s], label)
        Vertical lines.
    """
    return _save(stroboscopic_speeds_figure(speeds, strobes, states=states, marks=marks, title=title), _pyplot(), path)


@_figure_function
def stroboscopic_speeds_figure(speeds, strobes, *, states, marks=(), title: str = ""):
    """The figure of :func:`plot_stroboscopic_speeds`: laid out, unsaved (its arguments but ``path``)."""
    plt = _pyplot()
    roles = state_roles(states)
    lateral, si = roles.lateral(), roles.units
    panels = bifurcation_panels(roles)
    fig, axes = plt.subplots(1, len(panels), figsize=(5 * len(panels), 4.4), sharex=True, squeeze=False)
    axes = axes[0]
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, (panel, dofs) in zip(axes, panels, strict=True):
        for k, dof in enumerate(dofs):
            j = lateral.index(dof)
            for v, s in zip(speeds, strobes):
                s = np.asarray(s)
                ax.plot(
                    np.full(s.shape[0], kmh(v)),
                    _scaled(s[:, j], si.get(dof)),
                    ".",
                    ms=2.5,
                    color=colours[k % len(colours)],
                )
            ax.plot([], [], ".", color=colours[k % len(colours)], label=dof)
        for speed, label in marks:
            ax.axvline(kmh(speed), color="0.5", lw=0.8, ls=":")
            ax.text(kmh(speed), ax.get_ylim()[1], f" {label}", fontsize=7, va="top", color="0.3")
        unit = display_unit(si.get(dofs[0]))[1]
        ax.set(xlabel="speed [km/h]", ylabel=f"lateral displacement at t = k/f_a [{unit}]", title=panel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(title or "Stroboscopic samples versus speed")
    return fig
