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
    """Decorate a ``*_figure`` function: the figures it opened are closed when it fails (pyplot keeps every
    open figure)."""

    @functools.wraps(build)
    def wrapper(*args, **kwargs):
        plt = _pyplot()
        before = set(plt.get_fignums())
        try:
            return build(*args, **kwargs)
        except BaseException:
            for number in set(plt.get_fignums()) - before:
                plt.close(number)
            raise

    return wrapper


def plot_contact(geometry, path: str | Path) -> Path:
    """Rolling-radius difference and contact-angle difference versus y, and the contact points.

    Like the paper's Fig. 7: (a) Δr = r_R − r_L and (b) δ_R − δ_L against
    the wheelset lateral displacement; (c) where the right wheel touches its
    rail, on the wheel and on the rail, coloured by y.
    """
    return _save(contact_figure(geometry), _pyplot(), path)


@_figure_function
def contact_figure(geometry):
    """The figure of :func:`plot_contact`: laid out, unsaved (its arguments but ``path``)."""
    plt = _pyplot()
    g = geometry
    y_mm = 1e3 * g.y
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    axes[0].plot(y_mm, 1e3 * g.delta_r, lw=1.2)
    axes[0].set(xlabel="lateral displacement y [mm]", ylabel="Δr = r_R − r_L [mm]", title="(a) radius difference")
    axes[1].plot(y_mm, g.right.angle - g.left.angle, lw=1.2)
    axes[1].set(xlabel="lateral displacement y [mm]", ylabel="δ_R − δ_L [rad]", title="(b) contact-angle difference")
    for ax in axes[:2]:
        ax.grid(alpha=0.3)
        for j in g.jumps()["right"]:
            ax.axvline(1e3 * j, color="0.7", lw=0.6, ls="--")
    sc = axes[2].scatter(1e3 * g.right.s, 1e3 * (g.right.radius - g.nominal_radius), c=y_mm, s=4, cmap="viridis")
    axes[2].set(
        xlabel="position on the wheel from the tape circle s [mm]",
        ylabel="r − r0 [mm]",
        title="(c) contact points on the right wheel",
    )
    axes[2].grid(alpha=0.3)
    fig.colorbar(sc, ax=axes[2], label="y [mm]")
    fig.suptitle(f"Contact geometry {g.description}")
    _finish(fig)
    return fig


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
def time_histories_figure(
    result, names=None, window: float | None = None, *, zoom: float | None = 0.5
):
    """The figure of :func:`plot_time_histories`: laid out, unsaved (its arguments but ``path``)."""
    plt = _pyplot()
    roles = state_roles(result)
    names = roles.lateral() if names is None else tuple(names)
    ncols = 3 if zoom else 2
    widths = [3, 2, 2] if zoom else [3, 2]
    fig, axes = plt.subplots(
        len(names),
        ncols,
        figsize=(4.6 * ncols, 1.6 * len(names) + 1),
        squeeze=False,
        gridspec_kw={"width_ratios": widths},
    )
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
    fig.suptitle(_title(result))
    _finish(fig)
    return fig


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
    _finish(fig)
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
    _finish(fig)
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
                n = max(2, len(labels) // 2 + 1)
                if isinstance(locator, LogLocator):
                    axis.set_major_locator(LogLocator(base=10.0, numticks=n))
                else:
                    axis.set_major_locator(MaxNLocator(nbins=n - 1, steps=[1, 2, 2.5, 5, 10]))
                changed = True
        if not changed:
            return
        fig.tight_layout()


def _finish(fig) -> None:
    """Lay ``fig`` out (tight layout, then tick labels thinned where they crowd, :func:`declutter_ticks`)."""
    fig.set_dpi(FIGURE_DPI)
    fig.tight_layout()
    declutter_ticks(fig)
    fig._railsim_finished = True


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


def plot_stability(sweep, path: str | Path, critical=None, max_modes: int = 12) -> Path:
    """Root locus, damping ratios and frequencies versus speed, and the critical mode shape.

    Six panels: (a) the root locus (Re s against Im s / 2π) of the drawn
    modes, zoomed to the least-damped ones (:func:`root_locus_limits`), an
    open circle at the lowest and a filled one at the highest speed; (b) the
    damping ratio −Re s / |s| and (c) the damped frequency against speed;
    (d, e) the critical mode shape as vector diagrams, translations [mm] and
    rotations [mrad] of one eigenvector scaled so that its largest
    translation is 1 mm (so the two panels compare: a rotation of 1 mrad per
    mm), phases relative to that translation; (f) the legend. The modes drawn
    are the ``max_modes`` oscillatory tracked modes with the smallest damping
    ratio anywhere in the sweep, each in its own colour and labelled by its
    dominant DOFs (:func:`railsim.stability.linear.label_mode`) and its frequency
    where it is least damped.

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
    """
    return _save(stability_figure(sweep, critical=critical, max_modes=max_modes), _pyplot(), path)


@_figure_function
def stability_figure(sweep, critical=None, max_modes: int = 12):
    """The figure of :func:`plot_stability`: laid out, unsaved (its arguments but ``path``)."""
    plt = _pyplot()
    modes = least_damped_modes(sweep, max_modes)
    colours = distinct_colours(len(modes))
    labels = mode_labels(sweep, modes)
    speeds_kmh = kmh(np.asarray(sweep.values, dtype=float))
    fig, axes = plt.subplots(2, 3, figsize=(16, 9.2))
    locus, damping, freq, trans, rot, legend = axes.ravel()
    for m, colour, label in zip(modes, colours, labels, strict=True):
        s = sweep.track(m)
        f = np.abs(s.imag) / (2 * np.pi)
        zeta = -s.real / np.maximum(np.abs(s), 1e-300)
        locus.plot(s.real, f, "-", color=colour, lw=1.1, label=label)
        locus.plot(s.real[0], f[0], "o", color=colour, mfc="white", ms=4)
        locus.plot(s.real[-1], f[-1], "o", color=colour, ms=4)
        damping.plot(speeds_kmh, zeta, "-", color=colour, lw=1.1)
        freq.plot(speeds_kmh, f, "-", color=colour, lw=1.1)
    xlim, ylim = root_locus_limits(sweep, modes)
    locus.axvline(0.0, color="k", lw=0.6)
    locus.set(xlim=xlim, ylim=ylim, xlabel="Re s [1/s]", ylabel="Im s / 2π [Hz]")
    locus.set_title(f"(a) root locus, {speeds_kmh[0]:.0f} (○) to {speeds_kmh[-1]:.0f} km/h (●)", fontsize=10)
    damping.axhline(0.0, color="k", lw=0.6)
    damping.set(xlabel="speed [km/h]", ylabel="damping ratio −Re s / |s| [-]", ylim=_damping_limits(sweep, modes))
    damping.set_title("(b) damping ratio", fontsize=10)
    freq.set(xlabel="speed [km/h]", ylabel="damped frequency [Hz]", ylim=(0.0, ylim[1]))
    freq.set_title("(c) frequency", fontsize=10)
    for ax in (locus, damping, freq):
        ax.grid(alpha=0.3)
    if critical is not None:
        s_c = critical.point.eigenvalues[0]
        locus.plot(s_c.real, abs(s_c.imag) / (2 * np.pi), "*", color="k", ms=10, label="critical mode")
        for ax in (damping, freq):
            ax.axvline(kmh(critical.speed), color="k", ls=":", lw=0.9)
        damping.text(
            kmh(critical.speed), damping.get_ylim()[1], f" {kmh(critical.speed):.1f} km/h", fontsize=8, va="top"
        )
        _mode_shape_panels(trans, rot, critical)
    else:
        trans.axis("off")
        rot.axis("off")
    handles, texts = locus.get_legend_handles_labels()
    legend.axis("off")
    legend.legend(
        handles,
        texts,
        loc="center",
        fontsize=8,
        frameon=False,
        title="tracked modes: dominant DOFs (frequency where least damped)",
    )
    fig.suptitle(f"Linear stability versus speed{sweep_note(sweep)}")
    _finish(fig)
    return fig


def sweep_note(sweep) -> str:
    """Title suffix with the sweep's note (e.g. where the equilibrium was lost), empty without one."""
    note = getattr(sweep, "note", "")
    return f" ({note})" if note else ""


#: Tracked modes whose largest damped frequency stays below this [Hz] are real (non-oscillatory) modes.
OSCILLATORY_HZ = 0.05
#: The root locus is zoomed to the real parts of this many least-damped modes.
ROOT_LOCUS_CORE = 4


def least_damped_modes(sweep, max_modes: int = 12) -> list[int]:
    """Tracked oscillatory modes (frequency above :data:`OSCILLATORY_HZ` somewhere), least damped first.

    Ranked by their smallest damping ratio −Re s / |s| over the sweep; the
    first ``max_modes``. When no mode oscillates, the real modes with the
    largest real part.
    """
    n = sweep.tracks.shape[1]
    tracks = [sweep.track(m) for m in range(n)]
    osc = [m for m in range(n) if np.max(np.abs(tracks[m].imag)) / (2 * np.pi) > OSCILLATORY_HZ]
    if osc:
        zeta = {m: float(np.min(-tracks[m].real / np.maximum(np.abs(tracks[m]), 1e-300))) for m in osc}
        return sorted(osc, key=lambda m: zeta[m])[:max_modes]
    return sorted(range(n), key=lambda m: -float(np.max(tracks[m].real)))[:max_modes]


def mode_labels(sweep, modes) -> list[str]:
    """Unique legend labels: the dominant DOFs of each mode (:func:`railsim.stability.linear.label_mode`) and its
    frequency [Hz] and the speed [km/h] where it is least damped.

    Near-degenerate pairs (e.g. the front and rear bogie versions of one
    mode) get more digits of the frequency until the labels differ, then a
    number.
    """
    from railsim.stability.linear import label_mode

    out: list[str] = []
    for m in modes:
        s = sweep.track(m)
        i = int(np.argmin(-s.real / np.maximum(np.abs(s), 1e-300)))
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


def root_locus_limits(sweep, modes, core: int = ROOT_LOCUS_CORE) -> tuple[tuple[float, float], tuple[float, float]]:
    """Axis limits of the root locus: (Re s [1/s], Im s / 2π [Hz]).

    The real axis spans the real parts over the sweep of the first ``core``
    of ``modes`` (the least damped), [lo, hi] with hi ≥ 0, widened by its
    width w = hi − lo to [lo − w, hi + w/4]; more damped parts of the other
    modes run off the left edge. The imaginary axis spans 0 to 1.1 times the
    largest frequency of ``modes``.
    """
    if not modes:
        return (-1.0, 1.0), (0.0, 1.0)
    re = np.concatenate([sweep.track(m).real for m in modes[:core]])
    lo, hi = float(np.min(re)), max(float(np.max(re)), 0.0)
    width = max(hi - lo, 1e-6 * max(abs(lo), 1.0), 1e-12)
    f_top = max(float(np.max(np.abs(sweep.track(m).imag))) for m in modes) / (2 * np.pi)
    return (lo - width, hi + 0.25 * width), (0.0, 1.1 * f_top if f_top > 0 else 1.0)


def _damping_limits(sweep, modes) -> tuple[float, float]:
    """Damping ratios of ``modes`` with a margin, 0 always in view."""
    if not modes:
        return -0.1, 1.0
    z = np.concatenate([-(s := sweep.track(m)).real / np.maximum(np.abs(s), 1e-300) for m in modes])
    lo, hi = min(float(np.min(z)), 0.0), max(float(np.max(z)), 0.0)
    pad = 0.08 * max(hi - lo, 1e-3)
    return lo - pad, hi + pad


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
        for n, z in items:
            if abs(z) < 0.02 * top:
                continue
            ax.annotate("", xy=(z.real, z.imag), xytext=(0, 0), arrowprops={"arrowstyle": "->", "lw": 0.8})
            tip = z * (1 + 0.06 * lim / abs(z))
            ax.text(tip.real, tip.imag, n, fontsize=7, ha="center", va="center")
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
    curves, path: str | Path, *, states, equilibrium=None, marks=(), title: str = "", message: str | None = None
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
        Written across the panels, e.g. why there are no curves (no figure is empty without a word).
    """
    fig = bifurcation_figure(curves, states=states, equilibrium=equilibrium, marks=marks, title=title, message=message)
    return _save(fig, _pyplot(), path)


@_figure_function
def bifurcation_figure(
    curves, *, states, equilibrium=None, marks=(), title: str = "", message: str | None = None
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
        for k, (speed, label) in enumerate(sorted(marks, key=lambda m: m[0])):  # labels one below the other
            ax.axvline(kmh(speed), color="0.5", lw=0.8, ls=":")
            ax.text(kmh(speed), ax.get_ylim()[1] * (0.95 - 0.07 * k), f" {label}", fontsize=7, va="top", color="0.3")
        if message or not curves:
            ax.text(0.5, 0.5, message or "no hunting branch", transform=ax.transAxes, ha="center", va="center",
                    fontsize=9, color="0.3", wrap=True)
        ax.set(xlabel="speed [km/h]", ylabel=f"lateral amplitude [{display_unit(si.get(dofs[0]))[1]}]", title=panel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[0].plot([], [], "k-", label="stable")
    axes[0].plot([], [], "k--", label="unstable")
    axes[0].plot([], [], "ko", mfc="none", ms=3.5, label="simulation")
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle(title or "Hunting amplitudes versus speed")
    _finish(fig)
    return fig


def plot_combination_spectrum(t, signal, peaks, path: str | Path, *, title: str = "", reference=None) -> Path:
    """Amplitude spectrum on log–log axes with its combination peaks labelled (paper, Figs. 11 and 23).

    Parameters
    ----------
    t, signal : array_like
        Uniform sample times [s] and samples (any unit; the axis shows that unit).
    peaks : sequence of railsim.analysis.CombinationPeak
        Rows of :func:`railsim.analysis.combination_peaks`, each marked at its
        frequency [Hz] and amplitude and labelled p·f_u + q·f_a (its frequency if unmatched).
    path : path
        The PNG to write.
    reference : (t, signal, label), optional
        A second spectrum drawn in grey, e.g. the steady-load case.
    """
    return _save(combination_spectrum_figure(t, signal, peaks, title=title, reference=reference), _pyplot(), path)


@_figure_function
def combination_spectrum_figure(t, signal, peaks, *, title: str = "", reference=None):
    """The figure of :func:`plot_combination_spectrum`: laid out, unsaved (its arguments but ``path``)."""
    from railsim.analysis import spectrum

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.8))
    curves = [] if reference is None else [(reference[0], reference[1], reference[2], "0.55")]  # underneath
    curves.append((t, signal, "unsteady load" if reference is not None else None, "C0"))
    for tt, yy, label, colour in curves:
        f, a = spectrum(np.asarray(tt), np.asarray(yy))
        ok = (f > 0) & (a > 0)
        ax.loglog(f[ok], a[ok], lw=0.8, color=colour, label=label)
    marks = sorted(peaks, key=lambda pk: pk.frequency)
    lo, hi = ax.get_ylim()
    top = max([hi] + [pk.amplitude for pk in marks])
    ax.set_ylim(lo, lo * (top / lo) ** (1 / 0.72))  # the top 28 % for the labels
    fig.tight_layout()
    # labels in rows along the top, side by side where they fit, joined to their peaks by leader lines
    to_pt = 72.0 / fig.dpi
    right_edge: list[float] = []  # per row, the right end of its last label [pt]
    for pk in marks:
        text = pk.label if pk.p is not None else f"{pk.frequency:.2f} Hz"
        x_pt = ax.transData.transform((pk.frequency, pk.amplitude))[0] * to_pt
        half = 0.3 * 7 * len(text) + 2.0
        row = next((k for k, r in enumerate(right_edge) if r < x_pt - half), len(right_edge))
        if row == len(right_edge):
            right_edge.append(-np.inf)
        right_edge[row] = x_pt + half
        ax.plot(pk.frequency, pk.amplitude, "v", color="C3", ms=4, zorder=3)
        ax.annotate(
            text,
            (pk.frequency, pk.amplitude),
            xytext=(pk.frequency, 0.97 - 0.055 * (row % 5)),
            textcoords=("data", "axes fraction"),
            fontsize=7,
            ha="center",
            va="top",
            arrowprops={"arrowstyle": "-", "lw": 0.4, "color": "0.5", "shrinkA": 1, "shrinkB": 4},
        )
    ax.set(xlabel="frequency [Hz]", ylabel="amplitude", title=title or "Spectrum and combination frequencies")
    ax.grid(alpha=0.3, which="both")
    if reference is not None:
        ax.legend(fontsize=8, loc="center left")
    _finish(fig)
    return fig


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
    (8–17); one colour per form. Forms as measured are normalised like the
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
                text = str(num) if num is not None else form.names[j]
                tip = zi + 0.05 * lim * (zi / abs(zi) if abs(zi) > 0 else 1.0)  # just beyond the arrow head
                ax.text(tip.real, tip.imag, text, color=colour, fontsize=7, ha="center", va="center", clip_on=True)
            ax.plot([], [], "-", color=colour, label=f"{label} ({form.frequency:.3f} Hz)")
        ax.set(xlim=(-lim, lim), ylim=(-lim, lim), aspect="equal", title=name)
        ax.set(xlabel=r"Re $A\,e^{i\alpha}$ (normalised)", ylabel=r"Im $A\,e^{i\alpha}$ (normalised)")
        ax.axhline(0.0, color="0.6", lw=0.5)
        ax.axvline(0.0, color="0.6", lw=0.5)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower left")
    fig.suptitle(title or "Vibration forms (vector diagrams)")
    _finish(fig)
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
        ax.set(xlabel="DOF number", ylabel="normalised amplitude", title=name, ylim=(0.0, 1.15))
        twin.set(ylabel="phase [deg]", ylim=(-200.0, 200.0), yticks=[-180, -90, 0, 90, 180])
        ax.grid(alpha=0.3)
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = twin.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, fontsize=6, loc="upper right")
    fig.suptitle(title or "Normalised vibration forms")
    _finish(fig)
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
    _finish(fig)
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
    _finish(fig)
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
    _finish(fig)
    return fig
