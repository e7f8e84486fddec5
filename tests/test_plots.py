"""Figures: units on the axes, RK4 Poincaré crossings, stroboscopic warnings, the stability figure, PNG files."""

from __future__ import annotations

import contextlib
import io
import json
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import hand_roles, moving

import railsim
import railsim.plots.figures as plots
from railsim.model.state_roles import state_roles
from railsim.plots.figures import (
    MIN_MAP_POINTS,
    critical_shape,
    display_unit,
    plot_sections,
    plot_stability,
    plot_time_histories,
    root_locus_limits,
    short_note,
    state_label,
)
from railsim.plots.simulation import poincare_crossings, settled_start, warn_short_map, write_simulation_plots
from railsim.running.simulate import SimulationResult
from railsim.stability.equilibrium import initial_state

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _figure_facts(fig) -> dict:
    """What a reviewer reads off a figure: per axes labels, limits, title, lines and legend texts."""
    axes = []
    for ax in fig.axes:
        leg = ax.get_legend()
        axes.append(
            {
                "xlabel": ax.get_xlabel(),
                "ylabel": ax.get_ylabel(),
                "title": ax.get_title(),
                "xlim": ax.get_xlim(),
                "ylim": ax.get_ylim(),
                "visible": ax.axison,
                "lines": [(np.asarray(ln.get_xdata()), np.asarray(ln.get_ydata()), ln.get_color()) for ln in ax.lines],
                "legend": [t.get_text() for t in leg.get_texts()] if leg is not None else [],
            }
        )
    sup = fig._suptitle.get_text() if fig._suptitle is not None else ""
    return {"axes": axes, "suptitle": sup}


@contextlib.contextmanager
def spy_figures():
    """Record the facts of every figure saved through railsim.plots.figures (it is then written as usual)."""
    seen: list[dict] = []
    original = plots._save

    def spy(fig, plt, path):
        seen.append({"path": str(path), **_figure_facts(fig)})
        return original(fig, plt, path)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(plots, "_save", spy)
        yield seen


def _is_png(path) -> bool:
    import matplotlib.image

    with open(path, "rb") as fh:
        if fh.read(8) != PNG_MAGIC:
            return False
    img = matplotlib.image.imread(path)
    return img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 200


# -- units -----------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "unit"),
    [
        ("y_w1", "mm"),
        ("z_c", "mm"),
        ("psi_w1", "mrad"),
        ("phi_f2", "mrad"),
        ("beta_c", "mrad"),
        ("dy_w1", "mm/s"),
        ("dz_f1", "mm/s"),
        ("dpsi_w1", "mrad/s"),
        ("dbeta_w3", "mrad/s"),
        ("y_hxL1", "mm"),
        ("y_sxR2", "mm"),
    ],
)
def test_state_units_come_from_the_derivation(vehicle_units, name, unit):
    assert display_unit(vehicle_units[name]) == (1e3, unit)
    assert state_label(name, vehicle_units[name]) == f"{name} [{unit}]"


@pytest.fixture(scope="module")
def vehicle_units() -> dict[str, str]:
    """SI unit of every state of the vehicle, from the derivation's state roles."""
    return state_roles(railsim.load_vehicle(aero="none")).units


def test_every_vehicle_state_has_a_unit_and_others_none(vehicle_units):
    units = {n: display_unit(u)[1] for n, u in vehicle_units.items()}
    assert all(units.values()), [n for n, u in units.items() if not u]
    counts = {u: sum(v == u for v in units.values()) for u in ("mm", "mrad", "mm/s", "mrad/s")}
    # y of 7 bodies, z of the frames and body, 8 damper states; psi (7), beta (7), phi (3); their velocities
    assert counts == {"mm": 7 + 3 + 8, "mrad": 7 + 7 + 3, "mm/s": 7 + 3, "mrad/s": 7 + 7 + 3}
    assert display_unit(None) == (1.0, "") and state_label("q") == "q"
    assert display_unit("rad/s") == (1e3, "mrad/s")
    assert display_unit("N") == (1.0, "N")  # other units are drawn as they are


@pytest.mark.slow
def test_section_axes_carry_the_unit_of_each_state_and_scale_its_values(tmp_path, vehicle_units):
    names = ["y_w1", "psi_w1", "dy_w1", "dpsi_w1", "y_hxL1"]
    pts = np.array([[1e-3, 2e-3, 0.1, 0.2, 5e-4], [2e-3, 1e-3, 0.2, 0.1, 6e-4]])
    pairs = [("dy_w1", "dpsi_w1"), ("psi_w1", "y_hxL1")]
    with spy_figures() as seen:
        plot_sections(pts, names, pairs, tmp_path / "bare.png")  # without units: as given, bare names
        path = plot_sections(pts, names, pairs, tmp_path / "s.png", units=vehicle_units)
    bare = seen[0]["axes"][0]
    assert (bare["xlabel"], bare["ylabel"]) == ("dy_w1", "dpsi_w1")
    np.testing.assert_allclose(bare["lines"][0][0], [0.1, 0.2])
    seen = seen[1:]
    assert _is_png(path)
    a, b = seen[0]["axes"][:2]
    assert (a["xlabel"], a["ylabel"]) == ("dy_w1 [mm/s]", "dpsi_w1 [mrad/s]")
    assert (b["xlabel"], b["ylabel"]) == ("psi_w1 [mrad]", "y_hxL1 [mm]")
    np.testing.assert_allclose(a["lines"][0][0], [100.0, 200.0])  # m/s -> mm/s
    np.testing.assert_allclose(b["lines"][0][1], [0.5, 0.6])  # m -> mm


# -- time histories --------------------------------------------------------------------------------------------------


def _sine_result(f=2.3, phase=0.4, amplitude=4e-3, h=1e-3, t_end=10.0, names=("y_w1",)) -> SimulationResult:
    """Every state in ``names`` a sinusoid with its velocity ``d<name>`` (exact), sampled every ``h`` s."""
    t = np.arange(0.0, t_end + 0.5 * h, h)
    w = 2 * np.pi * f
    cols, state_names, roles = [], [], []
    for k, n in enumerate(names):
        cols += [amplitude * np.sin(w * t + phase + k), amplitude * w * np.cos(w * t + phase + k)]
        state_names += [n, "d" + n]
        dof, _, body = n.partition("_")
        roles += moving(n, body, dof, "rad" if dof == "psi" else "m")
    bodies = tuple((b, "wheelset") for b in dict.fromkeys(r[2] for r in roles))
    roles = hand_roles(*roles, bodies=bodies)
    return SimulationResult(t, np.column_stack(cols), state_names, "ok", "", params={"V": 100 / 3.6}, roles=roles)


def test_time_histories_have_a_zoom_on_the_last_half_second_with_units(tmp_path):
    res = _sine_result(names=("y_w1", "psi_w1"))
    with spy_figures() as seen:
        path = plot_time_histories(res, tmp_path / "th.png", names=("y_w1", "psi_w1"), window=5.0)
    assert _is_png(path)
    ax = seen[0]["axes"]
    assert len(ax) == 6  # 2 rows x (history, zoom, phase plot)
    full, zoom, phase = ax[0], ax[1], ax[2]
    assert full["ylabel"] == "y_w1 [mm]" and phase["ylabel"] == "dy_w1 [mm/s]"
    assert ax[3]["ylabel"] == "psi_w1 [mrad]" and ax[5]["ylabel"] == "dpsi_w1 [mrad/s]"
    tz = zoom["lines"][0][0]
    assert tz[0] == pytest.approx(9.5, abs=1e-9) and tz[-1] == pytest.approx(10.0)
    # the zoom shows about one cycle per 1/2.3 s, its amplitude in mm
    assert np.max(np.abs(zoom["lines"][0][1])) == pytest.approx(4.0, rel=1e-3)
    with spy_figures() as seen:
        plot_time_histories(res, tmp_path / "th2.png", names=("y_w1",), zoom=None)
    assert len(seen[0]["axes"]) == 2


# -- Poincaré crossings of RK4 results -------------------------------------------------------------------------------


@pytest.mark.parametrize("h", [1e-3, 5e-3, 1e-2])
def test_rk4_crossings_of_a_sinusoid_at_the_known_times(h):
    f, phase = 2.3, 0.4
    w = 2 * np.pi * f
    res = _sine_result(f, phase, h=h, names=("y_w1",))
    tc, xc = poincare_crossings(res, "y_w1", -1)
    # y = A sin(w t + phase) falls through 0 where w t + phase = pi (2n + 1)
    n = np.arange(tc.size)
    exact = (np.pi * (2 * n + 1) - phase) / w
    assert tc.size == int(np.floor((w * 10.0 + phase - np.pi) / (2 * np.pi))) + 1
    np.testing.assert_allclose(tc, exact, rtol=0, atol=1e-6)
    assert np.all(xc[:, 0] == 0.0)
    np.testing.assert_allclose(xc[:, 1], -4e-3 * w, rtol=1e-4)  # dy_w1 = -A w there (cubic through 4 rows)


def test_rk4_crossings_off_the_inflection_need_the_hermite_cubic():
    # the level A/2 is crossed with curvature: linear interpolation is 1e-5 s off at h = 5 ms, the cubic is not
    f, phase, amplitude, h = 2.3, 0.4, 4e-3, 5e-3
    w = 2 * np.pi * f
    res = _sine_result(f, phase, amplitude, h=h)
    tc, _ = poincare_crossings(res, "y_w1", -1, value=0.5 * amplitude)
    exact = (5 * np.pi / 6 + 2 * np.pi * np.arange(tc.size) - phase) / w
    np.testing.assert_allclose(tc, exact, rtol=0, atol=1e-6)
    g = res.dof("y_w1") - 0.5 * amplitude
    k = np.flatnonzero((g[:-1] > 0) & (g[1:] <= 0))
    linear = res.t[k] - g[k] * h / (g[k + 1] - g[k])
    assert np.max(np.abs(linear - exact)) > 1e-5
    up, _ = poincare_crossings(res, "y_w1", +1)
    np.testing.assert_allclose(up, (2 * np.pi * np.arange(1, up.size + 1) - phase) / w, rtol=0, atol=1e-6)
    both, _ = poincare_crossings(res, "y_w1", 0)
    assert both.size == up.size + poincare_crossings(res, "y_w1", -1)[0].size and np.all(np.diff(both) > 0)


def test_other_states_are_interpolated_at_the_crossing():
    # z = cos with its velocity (Hermite), w = sin(2 w t) without one (cubic Lagrange)
    f, h = 2.3, 1e-3
    om = 2 * np.pi * f
    t = np.arange(0.0, 5.0 + 0.5 * h, h)
    x = np.column_stack([np.sin(om * t), om * np.cos(om * t), np.cos(om * t), -om * np.sin(om * t), np.sin(2 * om * t)])
    roles = hand_roles(
        *moving("y_w1", "w1", "y", "m"),
        *moving("z_c", "c", "z", "m"),
        ("y_hxL1", "internal", "c", "F_yhxL1", "m"),
        bodies=(("w1", "wheelset"), ("c", "car_body")),
    )
    res = SimulationResult(t, x, ["y_w1", "dy_w1", "z_c", "dz_c", "y_hxL1"], "ok", "", roles=roles)
    tc, xc = poincare_crossings(res)
    np.testing.assert_allclose(xc[:, 2], np.cos(om * tc), atol=1e-9)
    np.testing.assert_allclose(xc[:, 3], -om * np.sin(om * tc), atol=1e-6)
    np.testing.assert_allclose(xc[:, 4], np.sin(2 * om * tc), atol=1e-6)
    with pytest.raises(ValueError, match="direction"):
        poincare_crossings(res, direction=2)
    with pytest.raises(KeyError):
        poincare_crossings(res, "y_w9")


def test_rk4_crossings_of_the_vehicle_do_not_depend_on_the_output_interval():
    # the same RK4 steps stored every step and every 10 steps: the section found between coarse rows is the fine one
    model = railsim.load_vehicle(aero="steady", V=550 / 3.6)
    x0 = initial_state(model, disturbance=3e-3)
    fine = railsim.simulate(model, t_end=2.0, x0=x0, dt=1e-4)
    coarse = railsim.simulate(model, t_end=2.0, x0=x0, dt=1e-4, output_dt=1e-3)
    tf, xf = poincare_crossings(fine)
    tc, xc = poincare_crossings(coarse)
    assert tc.size == tf.size > 30  # ~21 Hz hunting of the wheelsets
    assert np.max(np.abs(tc - tf)) < 1e-7
    lateral = [coarse.state_names.index(n) for n in ("y_w2", "y_w3", "y_w4", "y_f1", "y_f2", "y_c")]
    assert np.max(np.abs(xc[:, lateral] - xf[:, lateral])) < 1e-7  # [m]


# -- write_simulation_plots ------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def unsteady_run(tmp_path_factory):
    """A 2 s RK4 run at 300 km/h under unsteady loads, its figures, what they show and the stderr lines."""
    model = railsim.load_vehicle(aero="unsteady", V=300 / 3.6)
    res = railsim.simulate(model, t_end=2.0, x0=initial_state(model, disturbance=3e-3), output_dt=1e-3)
    d = tmp_path_factory.mktemp("figures")
    err = io.StringIO()
    with spy_figures() as seen, contextlib.redirect_stderr(err):
        paths = write_simulation_plots(res, model, aero="unsteady", window=1.0, directory=d)
    return SimpleNamespace(
        result=res, model=model, paths=paths, figures={p["path"]: p for p in seen}, stderr=err.getvalue(), dir=d
    )


@pytest.mark.slow
def test_simulation_figures_are_valid_pngs(unsteady_run):
    names = sorted(p.rsplit("/", 1)[-1] for p in unsteady_run.paths)
    assert names == sorted(
        [
            "time_histories.png",
            "spectrum_y_w1.png",
            "poincare.png",
            "stroboscopic.png",
            "stroboscopic_bodies.png",
            "combination_spectrum_y_w1.png",
        ]
    )
    for p in unsteady_run.paths:
        assert _is_png(p), p


def test_rk4_run_gets_a_poincare_section_after_the_transient(unsteady_run):
    res = unsteady_run.result
    assert res.method == "rk4" and res.event_t.size == 0
    fig = unsteady_run.figures[str(unsteady_run.dir / "poincare.png")]
    t_start = settled_start(res, 1.0)
    assert t_start == pytest.approx(1.0)
    tc, _ = poincare_crossings(res)
    n = int(np.sum(tc >= t_start))
    assert f"{n} points from t = 1 s" in fig["suptitle"]
    assert sum(len(ax["lines"][0][0]) for ax in fig["axes"][:1]) == n
    assert fig["axes"][5]["xlabel"] == "dy_w1 [mm/s]" and fig["axes"][0]["ylabel"] == "y_w3 [mm]"


def test_short_stroboscopic_map_is_flagged_once(unsteady_run):
    # 1 s after the transient at f_a = 1 Hz: 2 samples (t = 1 and 2 s)
    f_a = unsteady_run.model.params["f_a"]
    assert f_a == pytest.approx(1.0)
    lines = [ln for ln in unsteady_run.stderr.splitlines() if ln.strip()]
    assert lines == ["railsim: the stroboscopic map has 2 points (< 50): simulate longer (--t-end)"]
    for name in ("stroboscopic.png", "stroboscopic_bodies.png"):
        assert "fewer than 50 points" in unsteady_run.figures[str(unsteady_run.dir / name)]["suptitle"]


@pytest.mark.slow
def test_enough_stroboscopic_points_give_no_warning(unsteady_run, capsys):
    warn_short_map(MIN_MAP_POINTS)
    assert capsys.readouterr().err == "" and short_note(MIN_MAP_POINTS) == ""
    warn_short_map(9)
    assert capsys.readouterr().err == "railsim: the stroboscopic map has 9 points (< 50): simulate longer (--t-end)\n"
    # f_a = 60 Hz: 61 samples in the settled second, no note, nothing on stderr (only the maps are drawn)
    d = unsteady_run.dir / "fast"
    stub = SimpleNamespace(params={"f_a": 60.0})
    with spy_figures() as seen, pytest.MonkeyPatch.context() as mp:
        for name in ("plot_time_histories", "plot_spectra", "plot_body_sections", "plot_combination_spectrum"):
            mp.setattr(plots, name, lambda *a, **k: "skipped")
        write_simulation_plots(unsteady_run.result, stub, aero="unsteady", window=1.0, directory=d)
    assert capsys.readouterr().err == ""
    strobe = next(f for f in seen if f["path"].endswith("/stroboscopic.png"))
    assert "61 points" in strobe["suptitle"] and "fewer" not in strobe["suptitle"]


@pytest.mark.slow
def test_simulate_command_writes_the_figures(tmp_path, capsys):
    from railsim.cli.main import main

    d = tmp_path / "plots"
    # hunting at 550 km/h: y_w1 crosses 0 about 21 times a second
    argv = ["simulate", "--speed", "550", "--t-end", "1", "--plot", str(d), "--json", "--quiet"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert {p.rsplit("/", 1)[-1] for p in out["plots"]} >= {"time_histories.png", "spectrum_y_w1.png", "poincare.png"}
    assert all(_is_png(p) for p in out["plots"])


# -- stability -------------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def stability():
    from railsim.stability.linear import critical_mode, critical_value, eigen_sweep

    model = railsim.load_vehicle(aero="none")
    sweep = eigen_sweep(model, "V", np.arange(100.0, 1500.0, 50.0) / 3.6)
    real = sweep.max_real()
    i = next(i for i in range(1, real.size) if real[i - 1] < 0 <= real[i])
    v = critical_value(model, "V", sweep.values[i - 1], sweep.values[i], n=2, xtol=0.05 / 3.6)
    return sweep, critical_mode(model, v, 0.1 / 3.6)


@pytest.mark.slow
def test_stability_figure_zooms_the_root_locus_on_the_modes_that_matter(stability, tmp_path):
    sweep, crit = stability
    with spy_figures() as seen:
        path = plot_stability(sweep, tmp_path / "stab.png", crit)
    assert _is_png(path)
    locus = seen[0]["axes"][0]
    lo, hi = locus["xlim"]
    all_real = np.concatenate([p.eigenvalues.real for p in sweep.points])
    assert all_real.min() < -1000.0  # the full spectrum reaches past -1000 1/s ...
    # ... the view spans the hunting modes (least real part about -44 1/s, up to +3.8 1/s at 1450 km/h)
    assert -150.0 < lo < -44.0 and float(all_real.max()) < hi < 30.0
    s_c = crit.point.eigenvalues[0]
    assert lo < s_c.real < hi and locus["ylim"][0] <= abs(s_c.imag) / (2 * np.pi) <= locus["ylim"][1]
    assert locus["xlabel"] == "Re s [1/s]" and locus["ylabel"] == "Im s / 2π [Hz]"


def test_stability_figure_has_unique_labels_and_colours(stability, tmp_path):
    sweep, crit = stability
    with spy_figures() as seen:
        plot_stability(sweep, tmp_path / "stab.png", crit, max_modes=12)
    locus, damping, freq, trans, rot, legend = seen[0]["axes"]
    labels = legend["legend"]
    assert len(labels) == 13 and len(set(labels)) == 13 and labels[-1] == "critical mode"
    states = set(sweep.points[0].states)
    for label in labels[:-1]:  # dominant DOFs first, then the frequency where least damped
        dofs, _, rest = label.partition(" (")
        assert set(dofs.split(", ")) <= states and " Hz at " in rest and rest.endswith("km/h)")
    mode_lines = locus["lines"][0::3][:12]  # path, lowest-speed marker, highest-speed marker per mode
    colours = [tuple(np.round(np.atleast_1d(c), 6)) if not isinstance(c, str) else c for *_, c in mode_lines]
    assert len(set(colours)) == 12
    assert damping["xlabel"] == "speed [km/h]" and damping["ylabel"].startswith("damping ratio")
    assert damping["ylim"][0] < 0.0 < damping["ylim"][1]  # the unstable mode's negative damping is in view
    assert freq["ylabel"] == "damped frequency [Hz]"
    assert (trans["xlabel"], trans["ylabel"]) == ("Re [mm]", "Im [mm]")
    assert (rot["xlabel"], rot["ylabel"]) == ("Re [mrad]", "Im [mrad]")
    assert trans["xlim"] == pytest.approx((-1.2, 1.2))  # the largest translation is 1 mm


def test_critical_mode_shape_is_one_eigenvector_in_mm_and_mrad(stability):
    _, crit = stability
    p = crit.point
    shape = critical_shape(p, 0)
    roles = state_roles(railsim.load_vehicle(aero="none"))
    assert {roles.role(n)["kind"] for n in shape} == {"position"}  # no velocities, no damper states
    trans = {n: z for n, z in shape.items() if roles.role(n)["unit"] == "m"}
    top = max(trans, key=lambda n: abs(trans[n]))
    assert shape[top] == pytest.approx(1.0 + 0j)
    v = p.vectors[:, 0]
    for n in ("psi_w1", "phi_f1", "y_c"):  # rad per m of the eigenvector = mrad per mm
        assert abs(shape[n]) == pytest.approx(abs(v[p.states.index(n)] / v[p.states.index(top)]), rel=1e-12)


@pytest.mark.slow
def test_stability_figure_stays_backward_compatible(stability, tmp_path):
    sweep, _ = stability
    with spy_figures() as seen:
        plot_stability(sweep, tmp_path / "a.png")
        plot_stability(sweep, tmp_path / "b.png", None, 3)
    assert _is_png(tmp_path / "a.png") and _is_png(tmp_path / "b.png")
    assert not seen[0]["axes"][3]["visible"] and len(seen[1]["axes"][5]["legend"]) == 3


def test_root_locus_limits_rule():
    tracks = [np.array([-40.0 + 100j, -10.0 + 100j, 2.0 + 100j]), np.array([-1200.0 + 50j, -900.0 + 60j])]
    sweep = SimpleNamespace(track=lambda m: tracks[m])
    (lo, hi), (f0, f1) = root_locus_limits(sweep, [0, 1], core=1)
    assert (lo, hi) == pytest.approx((-40.0 - 42.0, 2.0 + 10.5))  # width 42 1/s, not the -1200 of the other mode
    assert (f0, f1) == pytest.approx((0.0, 1.1 * 100.0 / (2 * np.pi)))


def test_plot_units_come_from_the_model_when_the_result_has_them(tmp_path):
    """A state whose name says nothing (a build_ode model) is drawn in the unit its result records."""
    import matplotlib.axes

    from railsim.plots.figures import plot_sections, state_units
    from railsim.running.simulate import SimulationResult

    t = np.linspace(0.0, 1.0, 101)
    X = np.column_stack([1e-3 * np.sin(2 * np.pi * t), 1e-3 * np.cos(2 * np.pi * t)])
    r = SimulationResult(t, X, ["lateral", "yaw"], "ok", "", state_units=["m", "rad"])
    assert state_units(r) == {"lateral": "m", "yaw": "rad"}
    captured = {}
    original = matplotlib.axes.Axes.set

    def spy(self, **kw):
        captured.update({k: v for k, v in kw.items() if k in ("xlabel", "ylabel")})
        return original(self, **kw)

    matplotlib.axes.Axes.set = spy
    try:
        plot_sections(X, r.state_names, [("lateral", "yaw")], tmp_path / "s.png", units=state_units(r))
    finally:
        matplotlib.axes.Axes.set = original
    assert captured == {"xlabel": "lateral [mm]", "ylabel": "yaw [mrad]"}
    plot_sections(X, r.state_names, [("lateral", "yaw")], tmp_path / "t.png")  # without units: names say nothing
