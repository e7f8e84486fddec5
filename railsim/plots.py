"""Figures (matplotlib, Agg backend): contact geometry (paper, Fig. 7) and time histories."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_contact(geometry, path: str | Path) -> Path:
    """Rolling-radius difference and contact-angle difference versus y, and the contact points.

    Like the paper's Fig. 7: (a) Δr = r_R − r_L and (b) δ_R − δ_L against
    the wheelset lateral displacement; (c) where the right wheel touches its
    rail, on the wheel and on the rail, coloured by y.
    """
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
    return _save(fig, plt, path)


LATERAL = ("y_w1", "y_w2", "y_w3", "y_w4", "y_f1", "y_f2", "y_c")


def plot_time_histories(result, path: str | Path, names=LATERAL, window: float | None = None) -> Path:
    """Time histories and phase trajectories of the lateral motions (paper, Figs. 9 and 12).

    Left column: y(t) [mm]; right column: ẏ against y over the final
    ``window`` seconds (all of the run for None).
    """
    plt = _pyplot()
    fig, axes = plt.subplots(len(names), 2, figsize=(11, 1.6 * len(names) + 1), squeeze=False)
    sel = result.window(window)
    for row, name in enumerate(names):
        y = 1e3 * result.dof(name)
        v = 1e3 * result.dof("d" + name) if ("d" + name) in result.state_names else np.gradient(y, result.t)
        axes[row, 0].plot(result.t, y, lw=0.7)
        axes[row, 0].set_ylabel(f"{name} [mm]")
        axes[row, 1].plot(y[sel], v[sel], lw=0.5)
        axes[row, 1].set_ylabel(f"d{name} [mm/s]")
        for ax in axes[row]:
            ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    axes[-1, 1].set_xlabel("lateral displacement [mm]")
    fig.suptitle(_title(result))
    return _save(fig, plt, path)


def plot_sections(points, state_names, pairs, path: str | Path, title: str = "") -> Path:
    """Projections of Poincaré-section or stroboscopic points on pairs of states (Figs. 10 and 14).

    ``points`` has one row per point and one column per state of ``state_names``.
    """
    plt = _pyplot()
    n = len(pairs)
    cols = min(3, n)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 3.6 * rows), squeeze=False)
    pts = np.asarray(points)
    for k, (a, b) in enumerate(pairs):
        ax = axes[k // cols, k % cols]
        ia, ib = state_names.index(a), state_names.index(b)
        ax.plot(1e3 * pts[:, ia], 1e3 * pts[:, ib], ".", ms=3)  # m -> mm, rad -> mrad
        ax.set(xlabel=f"{a} [mm or mrad]", ylabel=f"{b} [mm or mrad]")
        ax.grid(alpha=0.3)
    for k in range(n, rows * cols):
        axes[k // cols, k % cols].axis("off")
    fig.suptitle(title or f"{pts.shape[0]} points")
    return _save(fig, plt, path)


def plot_spectra(results: dict, path: str | Path, name: str = "y_w1", window: float | None = None) -> Path:
    """Amplitude spectra of one DOF on log axes, one curve per labelled result (Fig. 11)."""
    from railsim.analysis import spectrum

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for label, res in results.items():
        sel = res.window(window)
        f, a = spectrum(res.t[sel], res.dof(name)[sel])
        ax.loglog(f[1:], 1e3 * a[1:], lw=0.9, label=label)
    ax.set(xlabel="frequency [Hz]", ylabel=f"amplitude of {name} [mm]", title=f"Spectrum of {name}")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    return _save(fig, plt, path)


def _title(result) -> str:
    speed = result.params.get("V")
    parts = [f"{3.6 * speed:.0f} km/h" if speed else "", result.attrs.get("aero", ""), result.attrs.get("contact", "")]
    return ", ".join(p for p in parts if p)


def _save(fig, plt, path: str | Path) -> Path:
    """Write the figure atomically (a temporary file in the target's directory, renamed) and close it."""
    from railsim.atomic import atomic_write

    fig.tight_layout()
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower() or "png"
    try:
        atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110, format=fmt))
    finally:
        plt.close(fig)
    return path


def plot_stability(sweep, path: str | Path, critical=None, max_modes: int = 12) -> Path:
    """Root locus coloured by speed, damping ratios versus speed, and the critical mode shape."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    kmh = 3.6 * sweep.values
    # the least-damped tracked modes at the end of the sweep
    order = np.argsort([-sweep.track(m)[-1].real for m in range(sweep.tracks.shape[1])])[:max_modes]
    for m in order:
        s = sweep.track(m)
        sc = axes[0].scatter(s.real, s.imag / (2 * np.pi), c=kmh, s=10, cmap="viridis")
        zeta = -s.real / np.maximum(np.abs(s), 1e-300)
        axes[1].plot(kmh, zeta, lw=1, label=sweep.labels[m][:28])
    axes[0].axvline(0, color="k", lw=0.6)
    axes[0].set(xlabel="Re s [1/s]", ylabel="Im s / 2π [Hz]", title="root locus")
    fig.colorbar(sc, ax=axes[0], label="speed [km/h]")
    axes[1].axhline(0, color="k", lw=0.6)
    axes[1].set(xlabel="speed [km/h]", ylabel="damping ratio", title="least-damped modes", ylim=(-0.2, 0.6))
    axes[1].legend(fontsize=6)
    if critical is not None:
        shape = critical.shape
        for name, (amp, ph) in shape.items():
            if amp > 0.05:
                axes[2].annotate(
                    "",
                    xy=(amp * np.cos(ph), amp * np.sin(ph)),
                    xytext=(0, 0),
                    arrowprops={"arrowstyle": "->", "lw": 0.8},
                )
                axes[2].text(1.05 * amp * np.cos(ph), 1.05 * amp * np.sin(ph), name, fontsize=6)
        axes[2].set(
            xlim=(-1.2, 1.2),
            ylim=(-1.2, 1.2),
            aspect="equal",
            title=f"mode shape at {3.6 * critical.speed:.1f} km/h, {critical.frequency_hz:.2f} Hz",
        )
    else:
        axes[2].axis("off")
    for ax in axes[:2]:
        ax.grid(alpha=0.3)
    return _save(fig, plt, path)


#: Panels of the bifurcation diagram (paper, Fig. 8): wheelsets, frames, car body.
BIFURCATION_PANELS = (
    ("wheelsets", ("y_w1", "y_w2", "y_w3", "y_w4")),
    ("frames", ("y_f1", "y_f2")),
    ("car body", ("y_c",)),
)


def branch_curves(path=None, shoot=None, label: str = "") -> list[dict]:
    """Curves of :func:`plot_bifurcation` for one hunting branch: the cycles reached by simulation
    (``railsim.critical.CriticalSpeedResult`` of path following) as markers, the continued orbits (of
    shooting) as lines."""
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
                "amplitudes": {n: [s.amplitudes[n] for s in pts] for n in LATERAL},
                "stable": [s.stable for s in pts],
            }
        )
    return out


def plot_bifurcation(curves, path: str | Path, *, equilibrium=None, marks=(), title: str = "") -> Path:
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
    equilibrium : (speed, stable) arrays, optional
        The equilibrium (amplitude 0), solid where linearly stable.
    marks : sequence of (speed [m/s], label)
        Vertical lines, e.g. the nonlinear critical speed.
    """
    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4), sharex=True)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, (panel, dofs) in zip(axes, BIFURCATION_PANELS, strict=True):
        for k, dof in enumerate(dofs):
            c = colours[k % len(colours)]
            for curve in curves:
                v = 3.6 * np.asarray(curve["speed"])
                a = 1e3 * np.asarray(curve["amplitudes"][dof])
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
            v_eq, st_eq = 3.6 * np.asarray(equilibrium[0]), np.asarray(equilibrium[1], dtype=bool)
            ax.plot(np.where(st_eq, v_eq, np.nan), np.zeros_like(v_eq), "k-", lw=1.0)
            ax.plot(np.where(~st_eq, v_eq, np.nan), np.zeros_like(v_eq), "k--", lw=1.0)
        ax.set_ylim(bottom=0.0)
        for speed, label in marks:
            ax.axvline(3.6 * speed, color="0.5", lw=0.8, ls=":")
            ax.text(3.6 * speed, ax.get_ylim()[1] * 0.95, f" {label}", fontsize=7, va="top", color="0.3")
        ax.set(xlabel="speed [km/h]", ylabel="lateral amplitude [mm]", title=panel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    axes[0].plot([], [], "k-", label="stable")
    axes[0].plot([], [], "k--", label="unstable")
    axes[0].plot([], [], "ko", mfc="none", ms=3.5, label="simulation")
    axes[0].legend(fontsize=7, loc="upper left")
    fig.suptitle(title or "Hunting amplitudes versus speed")
    return _save(fig, plt, path)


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
    return _save(fig, plt, path)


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
                raise ValueError("give either all forms as measured or all normalised")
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
    return _save(fig, plt, path)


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
    return _save(fig, plt, path)


#: The bodies of :func:`plot_body_sections`: (lateral displacement state, panel title).
BODY_SECTIONS = (
    ("y_w1", "wheelset 1"),
    ("y_w2", "wheelset 2"),
    ("y_w3", "wheelset 3"),
    ("y_w4", "wheelset 4"),
    ("y_f1", "front frame"),
    ("y_f2", "rear frame"),
    ("y_c", "car body"),
)


def plot_body_sections(
    result, period: float, path: str | Path, *, t_start: float | None = None, title: str = ""
) -> Path:
    """Stroboscopic map of each body projected on its own (y, ẏ) plane (paper, Sect. 3.2, Figs. 13, 14 and 22).

    Seven panels — the four wheelsets, the two frames and the car body —
    each the states sampled every ``period`` seconds
    (:meth:`railsim.simulate.SimulationResult.stroboscopic`), lateral
    displacement y [mm] against lateral velocity ẏ [mm/s]. A quasi-periodic
    response fills a closed curve, a periodic one (period a multiple of
    ``period``) gives isolated points.

    Parameters
    ----------
    result : SimulationResult
        A run of the vehicle (states ``y_*`` and ``dy_*``; a missing velocity is
        differentiated from the displacement).
    period : float
        Sampling period [s], e.g. 1/f_a.
    path : path
        The PNG to write.
    t_start : float, optional
        First sample time [s]; by default the middle of the run (the first
        half is taken as transient).
    """
    plt = _pyplot()
    if t_start is None:
        t_start = result.t[0] + 0.5 * (result.t[-1] - result.t[0])
    ts, xs = result.stroboscopic(period, t_start)
    fig, axes = plt.subplots(2, 4, figsize=(16, 7.4))
    flat = axes.ravel()
    for ax, (name, body) in zip(flat, BODY_SECTIONS):
        y = 1e3 * xs[:, result.state_names.index(name)]  # m -> mm
        vname = "d" + name
        if vname in result.state_names:
            v = 1e3 * xs[:, result.state_names.index(vname)]  # m/s -> mm/s
        else:
            v = 1e3 * np.interp(ts, result.t, np.gradient(result.dof(name), result.t))
        ax.plot(y, v, ".", ms=3, color="k")
        sub = name.split("_", 1)[1]
        ax.set(xlabel=f"y_{sub} [mm]", ylabel=f"ẏ_{sub} [mm/s]", title=body)
        ax.grid(alpha=0.3)
    for ax in flat[len(BODY_SECTIONS) :]:
        ax.axis("off")
    fig.suptitle(title or f"Stroboscopic map every {period:g} s ({ts.size} points from t = {t_start:g} s)")
    return _save(fig, plt, path)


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
    return _save(fig, plt, path)


def plot_stroboscopic_speeds(speeds, strobes, path: str | Path, *, marks=(), title: str = "") -> Path:
    """Stroboscopic samples of the lateral DOFs against speed (unsteady loads, with the paper's Fig. 24).

    Parameters
    ----------
    speeds : sequence of float
        Speeds [m/s].
    strobes : sequence of numpy.ndarray
        Per speed the samples x(k/f_a) of the lateral DOFs in :data:`LATERAL` order [m], shape (K, 7):
        one point below the unsteady critical speed, a spread (the closed curve) above it.
    marks : sequence of (speed [m/s], label)
        Vertical lines.
    """
    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4), sharex=True)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, (panel, dofs) in zip(axes, BIFURCATION_PANELS, strict=True):
        for k, dof in enumerate(dofs):
            j = LATERAL.index(dof)
            for v, s in zip(speeds, strobes):
                s = np.asarray(s)
                ax.plot(np.full(s.shape[0], 3.6 * v), 1e3 * s[:, j], ".", ms=2.5, color=colours[k % len(colours)])
            ax.plot([], [], ".", color=colours[k % len(colours)], label=dof)
        for speed, label in marks:
            ax.axvline(3.6 * speed, color="0.5", lw=0.8, ls=":")
            ax.text(3.6 * speed, ax.get_ylim()[1], f" {label}", fontsize=7, va="top", color="0.3")
        ax.set(xlabel="speed [km/h]", ylabel="lateral displacement at t = k/f_a [mm]", title=panel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(title or "Stroboscopic samples versus speed")
    return _save(fig, plt, path)
