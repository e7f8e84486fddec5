"""Simulation: integrators, equilibrium, results files, physical behaviour and failure handling."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO

import modelgen
import railsim
from railsim.analysis import harmonics, spectrum
from railsim.running.simulate import SimulationResult, simulate
from railsim.stability.equilibrium import equilibrium, initial_state, residual_scale

RAILSIM = str(Path(sys.executable).parent / "railsim")


@pytest.fixture(scope="module")
def oscillator(build_cache):
    return modelgen.build_ode("sim_oscillator", ["q", "v"], ["v", "-w^2*q"], {"w": 2.0})


def test_rk4_is_fourth_order_through_simulate(oscillator):
    errors = []
    for dt in (0.02, 0.01):
        r = simulate(oscillator, t_end=3.0, dt=dt, x0=[1.0, 0.0], chunk=0.37)  # chunks do not change the result
        assert r.ok and r.t[-1] == pytest.approx(3.0)
        errors.append(abs(r.dof("q")[-1] - np.cos(6.0)))
    assert 14 < errors[0] / errors[1] < 18


@pytest.mark.parametrize("method", ["radau", "bdf", "lsoda"])
def test_scipy_methods_use_the_compiled_jacobian(oscillator, method):
    r = simulate(oscillator, t_end=2.0, x0=[1.0, 0.0], method=method, rtol=1e-9, atol=1e-12)
    assert r.ok, r.message
    np.testing.assert_allclose(r.dof("q"), np.cos(2 * r.t), atol=2e-6)


def test_same_run_twice_is_bitwise_identical():
    model = railsim.load_vehicle(aero="unsteady", V=400 / 3.6)
    x0 = initial_state(model)
    a = simulate(model, t_end=0.5, x0=x0)
    b = simulate(model, t_end=0.5, x0=x0)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.t, b.t)


def test_parameters_of_a_run_are_arguments_and_the_model_is_unchanged():
    model = railsim.load_vehicle(aero="steady", V=400 / 3.6)
    x0 = initial_state(model)
    a = simulate(model, t_end=0.2, x0=x0, params={"V": 450 / 3.6})
    b = simulate(model, t_end=0.2, x0=x0, V=450 / 3.6)
    c = simulate(model.with_params(V=450 / 3.6), t_end=0.2, x0=x0)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.x, c.x)
    assert a.params["V"] == 450 / 3.6 and model.params["V"] == 400 / 3.6
    assert not np.array_equal(a.x, simulate(model, t_end=0.2, x0=x0).x)  # the speed matters


def test_one_model_serves_several_threads_at_once():
    """Four runs at four speeds on one model object in four threads are the sequential runs bit for bit.

    The runs' parameter sets are copies of the model that share one compiled
    object: a speed kept in that object (as before parameters were passed)
    would be the last thread's for all four.  Each C loop also has its own
    work array, so runs that overlap without the GIL cannot disturb each other.
    """
    import threading

    model = railsim.load_vehicle(aero="steady")
    x0 = initial_state(model, disturbance=3e-3)
    speeds = [300 / 3.6, 400 / 3.6, 500 / 3.6, 550 / 3.6]
    alone = [simulate(model, t_end=0.5, x0=x0, V=v).x[-1] for v in speeds]
    together: dict[int, np.ndarray] = {}
    start = threading.Barrier(len(speeds))

    def run(k: int) -> None:
        start.wait()  # all four enter the C loop together
        together[k] = simulate(model, t_end=0.5, x0=x0, V=speeds[k]).x[-1]

    threads = [threading.Thread(target=run, args=(k,)) for k in range(len(speeds))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for k in range(len(speeds)):
        assert np.array_equal(together[k], alone[k]), speeds[k]


@pytest.mark.slow
def test_netcdf_round_trip(tmp_path):
    model = railsim.load_vehicle(aero="steady", V=300 / 3.6)
    r = simulate(model, t_end=0.2, x0=initial_state(model), output_dt=1e-3)
    path = r.save(tmp_path / "run.nc")
    back = SimulationResult.load(path)
    assert np.array_equal(back.t, r.t) and np.array_equal(back.x, r.x)
    assert back.state_names == r.state_names and back.status == r.status and back.message == r.message
    assert back.params == r.params and back.model_hash == r.model_hash == model.fingerprint
    assert back.attrs["contact"] == "S1002/60E1 1:40"
    ds = r.to_xarray()
    assert ds["y_w1"].dims == ("time",) and float(ds["V"]) == pytest.approx(300 / 3.6)


def test_equilibrium_is_static_and_leans_with_the_crosswind():
    model = railsim.load_vehicle(aero="steady")
    x = equilibrium(model)
    f = model.rhs(0.0, x) / residual_scale(model)
    spins = [model.state_index(f"beta_w{i}") for i in range(1, 5)]
    assert np.abs(np.delete(f, spins)).max() < 1e-9  # only the neutral spin angles drift
    assert x[model.state_index("y_c")] > 5e-3  # F_2 > 0 pushes the car body to +y
    leeward = model.with_params(C_s2=-model.params["C_s2"])
    assert equilibrium(leeward)[model.state_index("y_c")] < -5e-3
    assert np.abs(equilibrium(model.with_aero("none"))[:27]).max() < 1e-9  # no load: the centred state


def test_below_the_critical_speed_a_disturbance_decays():
    model = railsim.load_vehicle(aero="none", V=200 / 3.6)
    r = simulate(model, t_end=6.0, x0=initial_state(model, disturbance=3e-3), output_dt=1e-3)
    assert r.ok
    assert r.amplitude("y_w1", window=1.0) < 0.05 * 3e-3


def test_unsteady_loads_force_the_response_at_their_frequency():
    model = railsim.load_vehicle(aero="unsteady", V=300 / 3.6)
    r = simulate(model, t_end=12.0, x0=equilibrium(model), output_dt=2e-3)
    sel = r.window(8.0)
    f_a = model.params["f_a"]
    amp, _ = harmonics(r.t[sel], r.dof("y_c")[sel], [f_a, 1.37 * f_a])
    assert amp[0] > 1e-4 and amp[0] > 50 * amp[1]
    f, a = spectrum(r.t[sel], r.dof("y_c")[sel])
    assert f[1 + np.argmax(a[1:])] == pytest.approx(f_a, abs=0.15)


def test_a_blow_up_stops_with_a_readable_partial_result(tmp_path):
    model = railsim.load_vehicle(aero="none", V=300 / 3.6)
    r = simulate(model, t_end=1.0, dt=2e-2, x0=initial_state(model), output_dt=2e-2)  # far beyond stability
    assert r.status in ("non-finite", "diverged"), r.message  # a blow-up, not a flange climb
    assert "t = " in r.message and r.t[-1] < 1.0
    assert np.all(np.isfinite(r.x))
    back = SimulationResult.load(r.save(tmp_path / "partial.nc"))
    assert back.status == r.status and back.x.shape == r.x.shape


def test_a_wheelset_past_the_flange_stops_the_run():
    # flangeless cones far above their critical speed: the hunting grows without bound
    model = railsim.load_vehicle(aero="none", contact="conical:0.3", V=700 / 3.6)
    x0 = np.zeros(model.n_states)
    for name in ("y_w1", "y_w2", "y_f1"):
        x0[model.state_index(name)] = 8e-3
    x0[model.state_index("dpsi_f1")] = 0.05
    r = simulate(model, t_end=5.0, x0=x0, flange_limit=0.012)
    assert r.status == "flange", r.message
    assert "passed the flange limit" in r.message and "y_w" in r.message
    assert np.max(np.abs(r.x[-1, :12:3])) > 0.012


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([RAILSIM, "simulate", *args], capture_output=True, text=True, cwd=REPO, env=os.environ)


@pytest.mark.slow
def test_cli_json_and_netcdf(tmp_path):
    out = tmp_path / "run.nc"
    r = run_cli("--speed", "300", "--aero", "unsteady", "--t-end", "4", "--out", str(out), "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["status"] == "ok" and d["simulated_s"] == pytest.approx(4.0)
    assert set(d["amplitudes_mm"]) == {"y_w1", "y_w2", "y_w3", "y_w4", "y_f1", "y_f2", "y_c"}
    assert d["out"] == str(out)
    back = SimulationResult.load(out)
    assert back.t[-1] == pytest.approx(4.0)
    # y_w1 over the final half of the run: below the critical speed the disturbance has decayed and the wheelset
    # follows the unsteady loads at f_a = 1 Hz (Table 2), measured 1.0007 Hz (0.02 Hz: a 2 s window of a decaying
    # transient; a 1 s run's 0.5 s window would only see its 2 Hz first bin)
    assert d["dominant_frequency_hz"] == pytest.approx(back.params["f_a"], abs=0.02)
    assert d["dominant_frequency_hz"] == pytest.approx(back.dominant_frequency("y_w1", 2.0), rel=1e-9)


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["--speed", "0"], "--speed must be positive"),
        (["--speed", "-100"], "--speed must be positive"),
        (["--speed", "300", "--aero", "gusty"], "--aero must be none, steady or unsteady"),
        (["--speed", "300", "--dt", "0"], "--dt must be positive"),
        (["--speed", "300", "--t-end", "-1"], "--t-end must be positive"),
        (["--speed", "300", "--method", "euler"], "--method must be one of"),
    ],
)
def test_cli_bad_arguments_fail_in_one_line(args, fragment):
    r = run_cli(*args)
    assert r.returncode == 2
    assert fragment in r.stderr and r.stderr.strip().count("\n") == 0, r.stderr


def test_dopri5_poincare_section_on_the_vehicle():
    from railsim.running.simulate import POINCARE_SECTION

    model = railsim.load_vehicle(aero="steady", V=550 / 3.6)
    x0 = initial_state(model)
    r = simulate(model, t_end=2.0, x0=x0, method="dopri5", rtol=1e-7, atol=1e-10, events=[POINCARE_SECTION])
    assert r.ok, r.message
    assert r.event_t.size > 10  # the front bogie oscillates through y_w1 = 0
    k = model.state_index("y_w1")
    assert np.abs(r.event_x[:, k]).max() < 1e-9  # on the section
    assert np.all(r.event_x[:, model.state_index("dy_w1")] < 0)  # crossed downwards
    ref = simulate(model, t_end=2.0, x0=x0, dt=2e-5, output_dt=1e-3)
    np.testing.assert_allclose(r.x[-1, :27], ref.x[-1, :27], atol=2e-6)
