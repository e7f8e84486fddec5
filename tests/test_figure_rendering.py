"""Every figure type the package writes, rendered and read back with matplotlib's renderer.

Each figure is built by its ``*_figure`` function (the laid-out Figure its
``plot_*`` function saves) from small synthetic inputs or short runs, and
:func:`check_figure` asserts what a reader would complain about: text off
the canvas, tick labels of one axis overlapping, an axis with data but
without a label and its unit, a title wider than the figure.  Some figures
get checks of their own: the wheel forces in the time histories, the
stability figure's band and marks, labels that do not overlap, the legend
of the bifurcation diagram off its data, the figure of a search that found
no cycle.
"""

from __future__ import annotations

import dataclasses
import functools
import re

import numpy as np
import pytest

import railsim
from railsim.plots import figures
from railsim.plots.contact import contact_overview_figure

#: A unit in brackets, e.g. ``[mm]``, ``[-]``, ``[m²/(rad/m)]``.
UNIT = re.compile(r"\[[^\]]+\]")
#: Axis labels of counts, which have no unit.
UNITLESS = {"DOF number"}
#: Two columns of axes are one column when their edges agree to this [px].
SAME_COLUMN_PX = 2.0


# -- the checks ------------------------------------------------------------------------------------------------------


def _drawn(text) -> bool:
    return text.get_visible() and bool(text.get_text().strip())


def _with_unit(label: str) -> bool:
    """Whether an axis label names its unit in brackets (or is a count, :data:`UNITLESS`)."""
    return label in UNITLESS or bool(UNIT.search(label))


def _has_data(ax) -> bool:
    return ax.axison and bool(ax.lines or ax.collections or ax.images or ax.patches)


def _labelled_below(ax, fig, renderer) -> bool:
    """Whether an axes below ``ax`` in its column (or its twin) carries an x label with a unit (one label for
    the column)."""
    box = ax.get_window_extent(renderer)
    for other in fig.axes:
        b = other.get_window_extent(renderer)
        column = abs(b.x0 - box.x0) < SAME_COLUMN_PX and abs(b.x1 - box.x1) < SAME_COLUMN_PX
        twin = column and abs(b.y0 - box.y0) < SAME_COLUMN_PX and abs(b.y1 - box.y1) < SAME_COLUMN_PX
        if other is not ax and column and (b.y1 <= box.y0 or twin) and _with_unit(other.get_xlabel()):
            return True
    return False


def _labelled_left(ax, fig, renderer) -> bool:
    """Whether an axes left of ``ax`` in its row carries a y label with a unit (e.g. a zoom on the same
    quantity beside the whole run)."""
    box = ax.get_window_extent(renderer)
    for other in fig.axes:
        b = other.get_window_extent(renderer)
        row = abs(b.y0 - box.y0) < SAME_COLUMN_PX and abs(b.y1 - box.y1) < SAME_COLUMN_PX
        if other is not ax and row and b.x1 <= box.x0 and _with_unit(other.get_ylabel()):
            return True
    return False


def check_figure(fig) -> None:
    """Assert the layout rules on a laid-out Figure.

    - every drawn text (tick labels whose tick is in view) lies inside the canvas;
    - no two drawn tick labels (major and minor) of one axis overlap;
    - every axes with data has a y label and an x label with a unit in
      brackets (a column of axes may share the x label of its bottom axes,
      a row the y label of its left axes; counts in :data:`UNITLESS` need none);
    - the figure title and every axes title are narrower than the figure.
    """
    from matplotlib.text import Text

    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    canvas = fig.bbox
    in_view, every_tick = set(), set()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            for minor in (False, True):
                every_tick |= {id(t) for t in axis.get_ticklabels(minor=minor)}
                labels = figures._drawn_tick_labels(axis, minor=minor)
                in_view |= {id(t) for t in labels}
    for text in fig.findobj(Text):
        if not _drawn(text) or (id(text) in every_tick and id(text) not in in_view):
            continue
        box = text.get_window_extent(renderer)
        inside = box.x0 >= canvas.x0 - 1 and box.y0 >= canvas.y0 - 1
        inside = inside and box.x1 <= canvas.x1 + 1 and box.y1 <= canvas.y1 + 1
        assert inside, f"text {text.get_text()[:60]!r} at {box.bounds} leaves the canvas {canvas.bounds}"
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            labels = figures._drawn_tick_labels(axis) + figures._drawn_tick_labels(axis, minor=True)
            boxes = [t.get_window_extent(renderer) for t in labels]
            for i in range(len(boxes)):
                for j in range(i + 1, len(boxes)):
                    assert not boxes[i].overlaps(boxes[j]), (
                        f"tick labels {labels[i].get_text()!r} and {labels[j].get_text()!r} overlap "
                        f"on the {axis.axis_name} axis of {ax.get_title()!r}"
                    )
        if _has_data(ax):
            y, x = ax.get_ylabel(), ax.get_xlabel()
            if y:
                assert _with_unit(y), f"y label {y!r} of {ax.get_title()!r} has no unit"
            else:
                assert _labelled_left(ax, fig, renderer), f"axes {ax.get_title()!r} has no y label"
            if x or ax.get_label() == "<colorbar>":  # a colorbar's label is its y label
                assert not x or _with_unit(x), f"x label {x!r} of {ax.get_title()!r} has no unit"
            else:
                assert _labelled_below(ax, fig, renderer), f"axes {ax.get_title()!r} has no x label"
        if _drawn(ax.title):
            assert ax.title.get_window_extent(renderer).width < canvas.width
    sup = fig._suptitle
    if sup is not None and _drawn(sup):
        assert sup.get_window_extent(renderer).width < canvas.width, f"title {sup.get_text()[:60]!r} too wide"


def _no_two_overlap(texts, renderer) -> None:
    """Assert that no two of ``texts`` overlap (an annotation's text, without its leader line)."""
    from matplotlib.text import Text

    boxes = [Text.get_window_extent(t, renderer) for t in texts]
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            assert not boxes[i].overlaps(boxes[j]), f"{texts[i].get_text()!r} and {texts[j].get_text()!r} overlap"


@pytest.fixture
def closing():
    """Close every figure a test opened."""
    plt = figures._pyplot()
    before = set(plt.get_fignums())
    yield
    for n in set(plt.get_fignums()) - before:
        plt.close(n)


def test_the_checks_fail_on_a_bad_figure(closing):
    """Off-canvas text, crowded ticks, an axis without a unit and a title wider than the page are caught."""
    plt = figures._pyplot()
    spoilers = (
        lambda fig, ax: ax.text(1.6, 0.5, "off the canvas", transform=ax.transAxes),
        lambda fig, ax: ax.set_xticks(np.linspace(0.0, 1.0, 60), [f"{v:.4f}" for v in np.linspace(0.0, 1.0, 60)]),
        lambda fig, ax: ax.set_ylabel("amplitude"),
        lambda fig, ax: fig.suptitle("a solver note " * 20),
    )
    for spoil in spoilers:
        fig, ax = plt.subplots(figsize=(4, 3))
        ax.plot([0.0, 1.0], [0.0, 1.0])
        ax.set(xlabel="x [m]", ylabel="y [m]", title="t")
        spoil(fig, ax)
        with pytest.raises(AssertionError):
            check_figure(fig)
        plt.close(fig)


def test_crowded_tick_labels_are_thinned(closing):
    """Values like a Poincaré section's (−1.1700 … −1.1680 mm) on a narrow axes crowd; after layout they do not."""
    plt = figures._pyplot()
    fig, ax = plt.subplots(figsize=(3.5, 2.2))
    x = np.linspace(-1.17005, -1.16795, 50)
    ax.plot(x, x**2, ".")
    ax.set(xlabel="y_w2 [mm]", ylabel="y_w3 [mm]")
    ax.ticklabel_format(useOffset=False)  # the plain values an engineer reads: long labels
    fig.set_dpi(figures.FIGURE_DPI)
    fig.tight_layout()
    with pytest.raises(AssertionError, match="overlap"):
        check_figure(fig)
    figures._finish(fig)
    check_figure(fig)
    ticks = [float(t.get_text().replace("−", "-")) for t in figures._drawn_tick_labels(ax.xaxis)]
    assert len(ticks) >= 2 and all(-1.1701 <= v <= -1.1679 for v in ticks)  # plain values, no offset


# -- inputs ------------------------------------------------------------------------------------------------------------


@functools.cache
def _run():
    """A 1.2 s run of the vehicle at 400 km/h with its output channels (about 0.2 s)."""
    model = railsim.load_vehicle(aero="steady").with_params(V=400 / 3.6)
    result = railsim.simulate(model, t_end=1.2)
    result.compute_outputs()
    return result


@functools.cache
def _stability():
    from railsim.stability.report import stability_report

    model = railsim.load_vehicle(aero="steady")
    return stability_report(model, np.arange(200.0, 601.0, 100.0) / 3.6)


def _form(f, amp, phase_deg, label):
    from railsim.analysis import VibrationForm
    from railsim.model.state_roles import state_roles, vehicle_dofs

    roles = state_roles(railsim.load_vehicle(aero="none"))
    names = vehicle_dofs(roles)
    return VibrationForm(
        names=names,
        frequency=f,
        amplitude=np.asarray(amp, dtype=float),
        phase=np.radians(phase_deg),
        label=label,
        units=tuple(roles.unit(n) for n in names),
        numbers=tuple(range(1, len(names) + 1)),
    )


def _forms():
    """Two forms of 17 DOFs whose arrows bunch: most DOFs small and in phase, so their numbers crowd."""
    rng = np.random.default_rng(3)
    out = {}
    for label, f in (("steady f_s", 2.33), ("unsteady f_u", 2.29)):
        amp = np.r_[1.0, 0.9, 0.05 * rng.random(5), 1.0, 0.8, 0.05 * rng.random(8)]
        phase = np.r_[0.0, 175.0, 10.0 * rng.random(5), 0.0, 170.0, 10.0 * rng.random(8)]
        out[label] = _form(f, amp, phase, label)
    return out


def _model_labels(ax) -> list:
    """The texts of ``ax`` placed by the figure (arrow and peak labels), not its titles and axis labels."""
    return [t for t in ax.texts if _drawn(t)]


# -- the figures -------------------------------------------------------------------------------------------------------


def test_time_histories_show_the_wheel_forces_of_the_leading_wheelsets(closing):
    from railsim.model.output_channels import wheel_channels

    result = _run()
    fig = figures.time_histories_figure(result, window=0.5, zoom=0.5)
    check_figure(fig)
    by_label = {ax.get_ylabel(): ax for ax in fig.axes if ax.axison and ax.get_subplotspec().colspan.start == 0}
    assert {"Q [kN]", "Y [kN]", "Y/Q [-]"} <= set(by_label)
    q = by_label["Q [kN]"]
    assert len(q.lines) == 4  # both wheels of w1 and w3, the leading wheelsets of the two bogies
    column = wheel_channels(result, "wheel load")[("w1", "L")]
    np.testing.assert_allclose(q.lines[0].get_ydata(), 1e-3 * result.y[:, column])
    assert 50.0 < float(np.mean(q.lines[0].get_ydata())) < 80.0  # a wheel load of the 2 x 4 wheels' share [kN]
    legend = next(ax.get_legend() for ax in fig.axes if ax.get_legend() is not None)
    assert [t.get_text() for t in legend.get_texts()][:2] == ["left wheel of w1", "right wheel of w1"]
    # without output channels, no force rows
    bare = dataclasses.replace(result, y=None, output_names=[], output_info=[])
    fig = figures.time_histories_figure(bare, window=0.5, zoom=0.5)
    assert "Q [kN]" not in {ax.get_ylabel() for ax in fig.axes}
    check_figure(fig)


def test_spectra_and_sections_and_body_maps(closing):
    result = _run()
    check_figure(figures.spectra_figure({"steady": result}, name="y_w1", window=0.6))
    si = figures.state_units(result)
    n = len(result.state_names)
    rng = np.random.default_rng(0)
    points = np.zeros((60, n))
    j = {name: result.state_names.index(name) for name in ("y_w2", "y_w3", "dy_w1")}
    points[:, j["y_w2"]] = -1.1700e-3 + 2e-6 * rng.random(60)  # a narrow range: long tick labels crowd
    points[:, j["y_w3"]] = -0.4e-3 + 0.4e-3 * rng.random(60)
    points[:, j["dy_w1"]] = -0.1166 + 1e-3 * rng.random(60)
    fig = figures.sections_figure(points, result.state_names, [("y_w2", "y_w3"), ("dy_w1", "y_w2")], units=si)
    check_figure(fig)
    check_figure(figures.body_sections_figure(result, 0.05, t_start=0.2))


def test_stability_figure_keeps_to_the_hunting_band_with_a_short_title(closing):
    report = _stability()
    long_note = "sweep stopped at V = 166.667: " + "the Newton iteration for the equilibrium did not converge " * 5
    sweep = dataclasses.replace(report.sweep, note=long_note, stopped_at=600.0 / 3.6)
    fig = figures.stability_figure(sweep, report.critical, smoothed=report.smoothed)
    check_figure(fig)
    title = fig._suptitle.get_text()
    assert title == "Linear stability versus speed (sweep stopped at 600 km/h)"
    notes = [t for t in fig.axes[5].texts if t.get_text().startswith("note: ")]
    assert len(notes) == 1 and notes[0].get_fontsize() < 8 and "\n" in notes[0].get_text()
    locus, damping, freq = fig.axes[:3]
    # above the hunting band only modes that become unstable are drawn (the 50 Hz contact-jump mode that
    # crosses at the linear critical speed), never a damped 400 Hz mode
    unstable = figures.unstable_modes(sweep)
    curves = [ln for ln in locus.lines if len(ln.get_ydata()) > 2]
    for ln in curves:
        if np.nanmax(np.asarray(ln.get_ydata(), dtype=float)) > figures.HUNTING_BAND_HZ:
            assert ln.get_linewidth() == figures.UNSTABLE_LINE_WIDTH, ln.get_label()
    assert sum(ln.get_linewidth() == figures.UNSTABLE_LINE_WIDTH for ln in curves) == min(len(unstable), 12)
    zeta_all = np.concatenate(
        [np.asarray(ln.get_ydata(), dtype=float) for ln in damping.lines if len(ln.get_ydata()) > 2]
    )
    assert (np.nanmin(zeta_all) < 0.0) == bool(unstable)  # the crossing is in view
    lo, hi = damping.get_ylim()
    assert lo < 0.0 < hi <= 1.1 * figures.DAMPING_VIEW_TOP
    zeta = np.concatenate([np.asarray(ln.get_ydata(), dtype=float) for ln in damping.lines if len(ln.get_ydata()) > 2])
    assert np.nanmax(zeta) < 0.999  # real modes (damping ratio 1) are not drawn
    vertical = {round(float(ln.get_xdata()[0]), 1) for ln in damping.lines if len(set(ln.get_xdata())) == 1}
    assert round(report.critical.speed * 3.6, 1) in vertical
    if report.smoothed is not None:
        assert round(report.smoothed.speed * 3.6, 1) in vertical
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes[3:5]:  # the critical mode's arrow labels
        assert _model_labels(ax)
        _no_two_overlap(_model_labels(ax), renderer)


def _curves(lo_kmh: float, hi_kmh: float, roles) -> list[dict]:
    """A subcritical branch: stable cycles from its fold at ``lo_kmh`` up, unstable ones back to ``hi_kmh``."""
    v = np.linspace(lo_kmh, hi_kmh, 40) / 3.6
    s = np.linspace(0.0, 1.0, 40)
    amps = {n: 1e-3 * (4.0 + 2.0 * k / 7) * np.sqrt(s) for k, n in enumerate(roles.lateral())}
    upper = {"label": "w1 (orbit)", "kind": "orbit", "speed": v, "amplitudes": amps, "stable": np.ones(40, bool)}
    lower = {
        "label": "w1 (simulation)",
        "kind": "simulation",
        "speed": v[::4],
        "amplitudes": {n: 0.5 * a[::4] for n, a in amps.items()},
        "stable": np.zeros(10, bool),
    }
    return [upper, lower]


@pytest.mark.parametrize(("lo", "hi"), [(300.0, 600.0), (1234.9, 1302.3)])  # the paper's range; a worn wheel
def test_bifurcation_legend_is_off_the_data(closing, lo, hi):
    from railsim.model.state_roles import state_roles

    model = railsim.load_vehicle(aero="steady")
    roles = state_roles(model)
    marks = [(lo / 3.6, f"fold {lo:.1f}"), ((lo + 0.4 * (hi - lo)) / 3.6, f"linear {lo + 0.4 * (hi - lo):.1f}")]
    fig = figures.bifurcation_figure(
        _curves(lo, hi, roles), states=model, equilibrium=(np.array([lo, hi]) / 3.6, [True, False]), marks=marks
    )
    check_figure(fig)
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        legend = ax.get_legend()
        assert legend is not None and not legend.get_window_extent(renderer).overlaps(ax.get_window_extent(renderer))
        _no_two_overlap(_model_labels(ax), renderer)
    assert {"stable", "unstable", "simulation"} <= {t.get_text() for t in fig.axes[0].get_legend().get_texts()}


def test_no_cycle_found_says_so_over_the_searched_range(closing):
    model = railsim.load_vehicle(aero="steady")
    fig = figures.bifurcation_figure([], states=model, speed_range=(200 / 3.6, 300 / 3.6))
    check_figure(fig)
    for ax in fig.axes:
        lo, hi = ax.get_xlim()
        assert lo <= 200.0 < 300.0 <= hi and hi - lo < 120.0  # the range searched, not -0.04 ... 0.04
        assert "no limit cycle found in 200–300 km/h" in [t.get_text() for t in ax.texts]


def test_combination_spectrum_labels_do_not_overlap(closing):
    from railsim.analysis import combination_peaks

    t = np.arange(0.0, 40.0, 1e-3)
    f_u, f_a = 2.29, 0.2  # the sidebands f_u ± f_a lie close beside f_u on a log axis
    y = 1e-3 * (
        3.0 * np.sin(2 * np.pi * f_u * t)
        + 0.6 * np.sin(2 * np.pi * (f_u - f_a) * t)
        + 0.5 * np.sin(2 * np.pi * (f_u + f_a) * t)
        + 0.4 * np.sin(2 * np.pi * f_a * t)
    )
    peaks = combination_peaks(t, y, f_a)
    fig = figures.combination_spectrum_figure(t, y, peaks, title="y_w1", si_unit="m", name="y_w1")
    check_figure(fig)
    (ax,) = fig.axes
    assert ax.get_ylabel() == "amplitude of y_w1 [mm]"
    labels = [t for t in _model_labels(ax) if not t.get_text().endswith("(no room)")]
    assert {"f_u − f_a", "f_u", "f_u + f_a"} <= {t.get_text() for t in labels}
    _no_two_overlap(labels, fig.canvas.get_renderer())


def test_vibration_form_numbers_do_not_overlap(closing):
    forms = _forms()
    renderer = None
    for fig in (figures.vibration_forms_figure(forms), figures.vibration_forms_figure(forms, zoom=5)):
        check_figure(fig)
        renderer = fig.canvas.get_renderer()
        for ax in fig.axes:
            labels = _model_labels(ax)
            assert labels
            _no_two_overlap(labels, renderer)
    check_figure(figures.normalised_forms_figure(forms))


def test_other_figures(closing):
    """Lyapunov convergence, stroboscopic samples against speed, contact geometry and a track record."""
    import railsim.track
    from railsim.contact.pair import profile_pair
    from railsim.model.state_roles import state_roles
    from railsim.plots.track import track_figure

    lengths = np.array([50.0, 100.0, 200.0, 400.0, 800.0])
    est = np.c_[0.1 / np.sqrt(lengths / 50), -0.5 / lengths, -2.0 - 1.0 / lengths]
    check_figure(figures.lyapunov_convergence_figure(lengths, est, reference=[0.0, 0.0, -2.0]))
    model = railsim.load_vehicle(aero="steady")
    n = len(state_roles(model).lateral())
    speeds = np.array([500.0, 520.0, 540.0]) / 3.6
    strobes = [np.zeros((5, n)), 1e-3 * np.ones((5, n)), 2e-3 * np.linspace(-1.0, 1.0, 5)[:, None] * np.ones(n)]
    marks = [(530.0 / 3.6, "unsteady 530.0")]
    check_figure(figures.stroboscopic_speeds_figure(speeds, strobes, states=model, marks=marks))
    pair = profile_pair("S1002", "60E1", points=201)
    check_figure(contact_overview_figure(pair.geometry, pair.conicity))
    check_figure(track_figure(railsim.track.synthetic_track("german-low", 300.0, seed=1)))
