"""DOPRI5 through :func:`railsim.simulate`: chunks that continue the step control, one output grid, event indices.

Known answers: the harmonic oscillator q'' = -w^2 q from (1, 0) is
q = cos wt, v = -w sin wt; a crossing of y_w1 = 0 falling has dy_w1 < 0,
rising dy_w1 > 0, and the two kinds alternate.

What "chunk independence" can mean here: every chunk ends on the output
grid, where the C loop shortens its last step to land.  That shortened step
changes the step sequence after it, so two chunkings differ by a fraction of
the method's own error (not by round-off); what carrying the step control
(``ctrl``) across chunks removes is the restart: a new initial-step guess and
a controller that forgot its last error, which costs RHS calls and, on the
oscillator, triples the difference.
"""

from __future__ import annotations

import numpy as np
import pytest

import modelgen
import railsim
from railsim.running.simulate import Event, SimulationResult, simulate
from railsim.stability.equilibrium import initial_state

W = 2.0  # oscillator frequency [rad/s]


@pytest.fixture(scope="module")
def oscillator(build_cache):
    return modelgen.build_ode("chunk_oscillator", ["q", "v"], ["v", "-w^2*q"], {"w": W})


def rhs_calls(result: SimulationResult) -> int:
    """The RHS calls in a DOPRI5 result's message ("DOPRI5: n steps (m rejected), k RHS calls, ...")."""
    return int(result.message.split(", ")[1].split()[0])


def restarted(model, x0, t_end: float, chunk: float, out_dt: float, rtol: float, atol: float) -> tuple[np.ndarray, int]:
    """The chunks of simulate's DOPRI5 loop, each restarting step-size control (the old behaviour).

    Returns the end state and the RHS calls.
    """
    k_end, per = int(np.floor(t_end / out_dt + 1e-9)), max(1, round(chunk / out_dt))
    t, x, k, calls = 0.0, np.asarray(x0, dtype=float), 0, 0
    while t < t_end:
        k += per
        t_next = k * out_dt if k < k_end else t_end
        r = model.core.dopri5(t, x, t_next, rtol=rtol, atol=atol, out_dt=out_dt, p=model.p)
        t, x, calls = t_next, r["x"][-1].copy(), calls + r["rhs_calls"]
    return x, calls


def test_chunks_keep_one_output_grid(oscillator):
    # 0.37 s chunks with 0.1 s rows: each chunk is rounded to 4 output intervals, so no row falls off the grid
    kw = {"t_end": 1.05, "x0": [1.0, 0.0], "method": "dopri5", "rtol": 1e-6, "atol": 1e-9, "output_dt": 0.1}
    a = simulate(oscillator, chunk=0.37, flange_limit=None, **kw)
    b = simulate(oscillator, chunk=10.0, flange_limit=None, **kw)
    grid = np.append(0.1 * np.arange(11), 1.05)  # t0 + k out_dt, then the end time
    np.testing.assert_array_equal(a.t, grid)
    np.testing.assert_array_equal(b.t, grid)
    np.testing.assert_allclose(a.dof("q"), np.cos(W * grid), atol=5e-6)  # the rows are where they say


@pytest.mark.parametrize("out_dt", [0.1, 0.01])
def test_chunks_continue_the_step_control_on_the_oscillator(oscillator, out_dt):
    """rtol 1e-6, 10 s: one call against 0.37 s chunks (26 boundaries).

    Measured: end states 5.6e-7 apart (restarting: 1.7e-6) against a global
    error of 2.6e-6 of the single call; 710 against 773 (0.01 s rows) or 794
    (0.1 s rows, chunks of 0.4 s) RHS calls, restarting 1100 or 1028.
    """
    kw = {"t_end": 10.0, "x0": [1.0, 0.0], "method": "dopri5", "rtol": 1e-6, "atol": 1e-9, "output_dt": out_dt}
    whole = simulate(oscillator, chunk=10.0, flange_limit=None, **kw)
    chunked = simulate(oscillator, chunk=0.37, flange_limit=None, **kw)
    assert whole.ok and chunked.ok
    np.testing.assert_array_equal(chunked.t, whole.t)
    exact = np.array([np.cos(W * 10.0), -W * np.sin(W * 10.0)])
    error = np.abs(whole.x[-1] - exact).max()
    assert 1e-6 < error < 5e-6  # the method's own error at this tolerance, the yardstick below
    boundaries = int(np.ceil(10.0 / (out_dt * round(0.37 / out_dt)))) - 1
    # chunking moves the end state by well under the method's error (measured 0.21 of it) ...
    gap = np.abs(chunked.x[-1] - whole.x[-1]).max()
    assert gap < 0.3 * error
    # ... and costs per boundary the first-stage call and the shortened landing step: at most 1 + 6 RHS calls
    extra = rhs_calls(chunked) - rhs_calls(whole)
    assert 0 <= extra <= 7 * boundaries
    # the test can fail: restarting the step control at every chunk breaks both bounds
    x_restart, calls_restart = restarted(oscillator, [1.0, 0.0], 10.0, 0.37, out_dt, 1e-6, 1e-9)
    assert np.abs(x_restart - whole.x[-1]).max() > 0.5 * error
    assert calls_restart - rhs_calls(whole) > 12 * boundaries


def test_chunks_continue_the_step_control_on_the_vehicle():
    """300 km/h, unsteady loads, 3 mm on wheelset 1, 2 s at rtol 1e-8: one call against 0.1 s chunks.

    Measured on two machines: end states 3.2e-6 and 1.4e-5 apart (relative
    to each state's range), against the single call's error of 2.8e-5 and
    2.3e-5 (from an rtol 1e-11 run).  The contact tables make the step
    sequence noisy (9 % of the steps rejected), so any change of it moves
    the end state by a fraction of the method error that depends on the
    machine's round-off; what chunking must not do is add error beyond the
    method's or pay for a restarted controller: 20996 against 21183 RHS
    calls (9.8 per boundary; restarting: 21 per boundary).
    """
    model = railsim.load_vehicle(aero="unsteady", V=300 / 3.6)
    x0 = initial_state(model)
    kw = {"t_end": 2.0, "x0": x0, "method": "dopri5"}
    whole = simulate(model, chunk=10.0, **kw)
    chunked = simulate(model, chunk=0.1, **kw)
    ref = simulate(model, chunk=10.0, rtol=1e-11, atol=1e-13, **kw)
    assert whole.ok and chunked.ok and ref.ok
    np.testing.assert_array_equal(chunked.t, whole.t)
    np.testing.assert_array_equal(whole.t, np.arange(2001) * 1e-3)
    scale = np.abs(ref.x).max(axis=0) + 1e-12
    error = (np.abs(whole.x[-1] - ref.x[-1]) / scale).max()
    gap = (np.abs(chunked.x[-1] - whole.x[-1]) / scale).max()
    assert gap < error  # measured 0.11 and 0.64 of it
    assert (np.abs(chunked.x[-1] - ref.x[-1]) / scale).max() < 2.0 * error  # measured 1.35
    # per boundary: the first-stage call, the landing step and at most one rejected attempt (1 + 6 + 6)
    assert rhs_calls(chunked) - rhs_calls(whole) <= 13 * 19


def test_events_say_which_one_fired(tmp_path):
    """Falling and rising crossings of y_w1 = 0 on the hunting vehicle: they alternate, with the sign of dy_w1."""
    model = railsim.load_vehicle(aero="steady", V=550 / 3.6)
    events = [Event("y_w1", 0.0, -1), Event("y_w1", 0.0, +1)]
    r = simulate(
        model, t_end=2.0, x0=initial_state(model), method="dopri5", rtol=1e-7, atol=1e-10, events=events, chunk=0.37
    )
    assert r.ok, r.message
    assert r.event_index.dtype.kind == "i" and r.event_index.shape == r.event_t.shape
    assert r.event_t.size > 20 and np.all(np.diff(r.event_t) > 0)
    assert set(np.diff(r.event_index).tolist()) == {-1, 1}  # falling, rising, falling, ...
    dy = r.event_x[:, model.state_index("dy_w1")]
    np.testing.assert_array_equal(r.event_index, np.where(dy < 0, 0, 1))
    assert np.abs(dy).min() > 1e-3  # real crossings [m/s], not grazing ones whose sign says little
    np.testing.assert_array_equal(r.poincare(0), r.event_x[dy < 0])
    # stored and read back
    back = SimulationResult.load(r.save(tmp_path / "events.nc"))
    np.testing.assert_array_equal(back.event_index, r.event_index)
    np.testing.assert_array_equal(back.event_t, r.event_t)
    # the events are attributes of one 0-d variable: the file keeps the single dimension time
    ds = r.to_xarray()
    assert dict(ds.sizes) == {"time": r.t.size} and ds["events"].attrs["n_events"] == r.event_t.size
    # a file written before event_index was stored still loads, with no indices
    del ds["events"].attrs["event_index"]
    ds.to_netcdf(tmp_path / "old.nc", engine="scipy")
    from railsim.running.result import ResultFileWarning

    with pytest.warns(ResultFileWarning, match="no checksum"):  # nor a checksum, which came later
        old = SimulationResult.load(tmp_path / "old.nc")
    assert old.event_index.size == 0 and old.event_t.size == r.event_t.size


def test_a_run_without_events_stores_no_indices(oscillator, tmp_path):
    r = simulate(oscillator, t_end=1.0, x0=[1.0, 0.0], method="dopri5", flange_limit=None)
    assert r.event_index.size == 0 and r.event_index.dtype.kind == "i"
    assert "event_index" not in r.to_xarray()
    assert SimulationResult.load(r.save(tmp_path / "none.nc")).event_index.size == 0
