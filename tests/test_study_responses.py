"""Study responses that are scalars of one run (issue 25): each equals its quantity computed here from the run.

Every run is short (at most 2 s of track, 5.5 s for comfort: a 5 s EN 12299
block), at the default RK4 step; studies have 2 to 4 cases.
"""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

import railsim
from railsim.studies.responses import ResponseSpec, run_case, run_response, simulate_run
from railsim.studies.spec import StudyError, load_study, parse_study, response_fields

SPEED_KMH = 300.0
V = SPEED_KMH / 3.6
RUN = {"speed_kmh": SPEED_KMH, "t_end": 2.0, "track": "german-low", "track_seed": 3}


@pytest.fixture(scope="module")
def model():
    return railsim.load_vehicle(aero="steady")


@pytest.fixture(scope="module")
def run(model):
    """The run every response of :data:`RUN` computes (the same call, so the same numbers)."""
    result = simulate_run(model, response_fields("yq_max", RUN, "test"))
    result.compute_outputs()
    return result


def spec(kind: str, **extra) -> ResponseSpec:
    return ResponseSpec(kind, response_fields(kind, {**RUN, **extra}, "test"))


def column(result, name: str) -> np.ndarray:
    return result.y[:, result.output_names.index(name)]


def sliding_mean_2m(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The centred 2 m moving average (EN 14363) by cumulative sums, independent of railsim's convolution."""
    n = int(round(2.0 / V / (t[1] - t[0])))
    c = np.concatenate(([0.0], np.cumsum(y)))
    out = np.empty_like(y)
    half = n // 2  # np.convolve(mode="same") centres the window so: samples i - half ... i - half + n - 1
    for i in range(y.size):
        a, b = max(i - half, 0), min(i - half + n, y.size)
        out[i] = (c[b] - c[a]) / n
    return out


def largest_sliding_mean(result, names: list[str], transform=lambda y: y) -> float:
    return max(float(np.max(np.abs(sliding_mean_2m(result.t, transform(column(result, n)))))) for n in names)


WHEELS = [f"{s}{i}" for i in range(1, 5) for s in "LR"]


def test_yq_sum_y_and_unloading_are_the_largest_2m_means_of_the_run(model, run):
    yq, _ = run_response(model, spec("yq_max"))
    assert yq == pytest.approx(largest_sliding_mean(run, [f"YQ_{w}" for w in WHEELS]), rel=1e-9)
    sum_y, details = run_response(model, spec("sumy_max"))
    assert sum_y == pytest.approx(largest_sliding_mean(run, [f"sumY_{i}" for i in range(1, 5)]), rel=1e-9)
    assert details["channel"].startswith("sumY_") and 0 < sum_y < details["limit"]  # N, below Prud'homme
    p = run.params
    q0 = p["g"] * (p["M_c"] + 2 * p["M_f"] + 4 * p["M_w"]) / 8  # static wheel load [N]
    unloading, _ = run_response(model, spec("unloading_max"))
    expected = largest_sliding_mean(run, [f"Q_{w}" for w in WHEELS], lambda q: np.maximum((q0 - q) / q0, 0.0))
    assert unloading == pytest.approx(expected, rel=1e-9) and 0 < unloading < 0.9


def en14363_rms(result, names: list[str], f0: float) -> float:
    """Largest 100 m sliding rms (10 m steps) of the signals band-passed f0 +- 2 Hz, written out here."""
    from scipy.signal import butter, sosfiltfilt

    fs = 1.0 / (result.t[1] - result.t[0])
    sos = butter(4, [f0 - 2.0, f0 + 2.0], btype="bandpass", fs=fs, output="sos")
    s = V * (result.t - result.t[0])
    best = 0.0
    for n in names:
        y = column(result, n)
        y = sosfiltfilt(sos, y - y.mean(), padlen=3 * (2 * sos.shape[0] + 1))
        for start in np.arange(0.0, s[-1] - 100.0 + 1e-9, 10.0):  # complete windows (the record is too short
            inside = (s >= start - 1e-9) & (s < start + 100.0 - 1e-9)  # to leave out the filter's settling)
            best = max(best, float(np.sqrt(np.mean(y[inside] ** 2))))
    return best


def test_en14363_rms_responses_are_the_band_passed_100m_rms(model, run):
    value, details = run_response(model, spec("sumy_rms", f0_hz=8.0))
    assert details["f0_hz"] == 8.0
    assert value == pytest.approx(en14363_rms(run, [f"sumY_{i}" for i in range(1, 5)], 8.0), rel=1e-9)
    acc, _ = run_response(model, spec("frame_acc_rms", f0_hz=8.0))
    assert acc == pytest.approx(en14363_rms(run, ["ay_f1", "ay_f2"], 8.0), rel=1e-9)


def test_an_expression_is_the_same_numpy_computation_on_the_run(model, run):
    s = spec("expression", expr="max(abs(Y_L1))/mean(Q_L1) + rms(y_w1 - mean(y_w1))*1000", unit="1", best="min")
    value, _ = run_response(model, s)
    y, q, yw = column(run, "Y_L1"), column(run, "Q_L1"), run.dof("y_w1")
    assert value == pytest.approx(np.max(np.abs(y)) / np.mean(q) + 1e3 * np.std(yw), rel=1e-12)
    # the final window only, and a parameter as a scalar: sum Y over the axle load
    s = spec("expression", expr="max(abs(sumY_1))/(M_w*g)", unit="1", best="min", window=0.5)
    value, _ = run_response(model, s)
    last = run.t >= run.t[-1] - 0.5
    expected = np.max(np.abs(column(run, "sumY_1")[last])) / (run.params["M_w"] * run.params["g"])
    assert value == pytest.approx(expected, rel=1e-12)


def test_comfort_is_the_en12299_index_of_the_worst_point(model):
    from railsim.assessment.comfort import mean_comfort_index, ride_comfort

    s = spec("comfort_nmv", t_end=5.5)
    value, details = run_response(model, s)
    report = ride_comfort(simulate_run(model, s.fields))
    # N_MV = 6 sqrt(sum of the squared 95th percentiles), the largest over the floor points
    by_point = {k: mean_comfort_index(*(p.mean.p95[d][0] for d in "xyz")) for k, p in report.points.items()}
    assert value == pytest.approx(max(by_point.values()), rel=1e-12)
    assert details["point"] == max(by_point, key=by_point.get) and 0 < value < 5  # not 'very uncomfortable'


def test_lyapunov_below_the_critical_speed_is_negative(model):
    from railsim.analysis.lyapunov import lyapunov_spectrum
    from railsim.studies.responses import vehicle_on_track

    fields = response_fields("lyapunov", {"speed_kmh": 200.0, "t_end": 2.0, "t_transient": 0.5}, "test")
    value, details = run_response(model, ResponseSpec("lyapunov", fields))
    assert fields["track"] == "ideal" and details["track"] == "ideal"
    vehicle, x0 = vehicle_on_track(model, fields)
    direct = lyapunov_spectrum(vehicle, x0, t_end=2.0, dt=1e-4, k=1, t_transient=0.5).exponents[0]
    assert value == direct and value < 0  # 200 km/h is far below the 351 km/h of hunting: disturbances decay


STUDY = """
[study]
design = "full"
aero = "steady"
{response}
[[factor]]
param = "K_py"
levels = [6.0e6, 9.0e6]
"""


def bad(response: str, message: str):
    return pytest.param(response, message, id=message[:40])


@pytest.mark.parametrize(
    ("response", "message"),
    [
        bad('response = { kind = "yq_maxx", speed_kmh = 300 }', "'yq_maxx' is not a response (did you mean yq_max"),
        bad('response = "yq_max"', "yq_max is a scalar of one run: give it as a table"),
        bad('response = { kind = "yq_max" }', "speed_kmh: missing"),
        bad('response = { kind = "yq_max", speed_kmh = 300, colour = 1 }', "response colour: unknown field"),
        bad('response = { kind = "yq_max", speed_kmh = 0 }', "speed_kmh = 0.0: must be a speed"),
        bad('response = { kind = "yq_max", speed_kmh = 300, track = "german-lo" }', "track = 'german-lo': not ideal"),
        bad('response = { kind = "comfort_nmv", speed_kmh = 300, t_end = 2 }', "needs at least one 5 s block"),
        bad('response = { kind = "sumy_rms", speed_kmh = 100, t_end = 2 }', "at least one 100 m window: 56 m"),
        bad(
            'response = { kind = "expression", expr = "max(Y_L1)", speed_kmh = 300 }', "(the expression response needs"
        ),
        bad(
            'response = { kind = "expression", expr = "max(Y_L1)", unit = "N", best = "lower", speed_kmh = 300 }',
            "best = 'lower': expected \"min\"",
        ),
    ],
)
def test_bad_response_tables_give_one_line(response, message):
    with pytest.raises(StudyError) as err:
        parse_study(tomllib.loads(STUDY.format(response=response)), "s.toml", known_params={"K_py"})
    text = str(err.value)
    assert message in text and "\n" not in text and text.startswith("s.toml: [study] response"), text


SIGNALS = ["t", "y_w1", "Y_L1", "Q_L1", "YQ_L1", "sumY_1"]


@pytest.mark.parametrize(
    ("expr", "message"),
    [
        ("max(abs(Y_L1))/mean(Q_L2)", "unknown signal 'Q_L2' (did you mean Q_L1"),
        ("Y_L1/Q_L1", "is a time series, not one number"),
        ("maximum(Y_L1)", "unknown function 'maximum'"),
        ("__import__('os').system('true')", "strings are not allowed"),
        ("__class__(Y_L1)", "'__class__' is not allowed"),
        ("max(Y_L1).real", "unexpected character '.'"),
        ("max(Y_L1) if 1 else 0", "unexpected"),
        ("mean(Y_L1, Q_L1)", "takes 1 argument"),
        ("max(abs(Y_L1)", "unclosed '('"),
    ],
)
def test_bad_expressions_are_refused_before_any_case_runs(expr, message):
    response = f'response = {{ kind = "expression", expr = "{expr}", unit = "1", best = "min", speed_kmh = 300 }}'
    data = tomllib.loads(STUDY.format(response=response))
    with pytest.raises(StudyError) as err:
        parse_study(data, "s.toml", known_params={"K_py": "N/m", "g": "m/s^2"}, known_signals=SIGNALS)
    text = str(err.value)
    assert message in text and "\n" not in text and text.startswith("s.toml: [study] response expr"), text


def test_a_critical_speed_as_a_table_is_the_same_study():
    named = "[study.options]\nmin_kmh = 200.0"
    a = parse_study(tomllib.loads(STUDY.format(response='response = "linear_critical_speed"\n' + named)), "a.toml")
    b = parse_study(
        tomllib.loads(STUDY.format(response='response = { kind = "linear_critical_speed", min_kmh = 200.0 }')), "b.toml"
    )
    assert a.fingerprint == b.fingerprint and a.as_dict()["response"] == "linear_critical_speed"
    assert b.response_spec.maximize and b.response_spec.best_phrase() == "best = highest linear critical speed"


def write_study(tmp_path: Path, response: str, best: str, values: dict[int, float]) -> Path:
    """A study directory of 2 cases and the nominal vehicle whose records hold ``values`` (no run)."""
    from railsim.studies.store import StudyStore

    text = STUDY.format(
        response=f'response = {{ kind = "expression", name = "{response}", expr = "max(abs(Y_L1))", '
        f'unit = "N", best = "{best}", speed_kmh = 300, t_end = 1 }}'
    ).replace("levels = [6.0e6, 9.0e6]", 'levels = [6.0e6, 9.0e6]\nunit = "N/m"')
    (tmp_path / "s.toml").write_text(text)
    spec = load_study(tmp_path / "s.toml")
    out = tmp_path / f"out-{best}"
    store = StudyStore(out, spec)
    for case in (spec.nominal_case(), *spec.cases()):
        store.write(
            {
                **case.as_dict(),
                "response": values[case.number],
                "response_name": response,
                "unit": "N",
                "status": "ok",
                "error": None,
            }
        )
    return out


@pytest.mark.parametrize(("best", "level", "word"), [("min", 2, "lowest"), ("max", 1, "highest")])
def test_the_report_takes_the_optimum_in_the_response_s_direction(tmp_path, capsys, best, level, word):
    from railsim.cli.main import main

    out = write_study(tmp_path, "peak_Y", best, {0: 15e3, 1: 20e3, 2: 12e3})  # K_py 6e6 -> 20 kN, 9e6 -> 12 kN
    assert main(["study", "report", str(out), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["analysis"]["factors"][0]["best_level"] == level and report["best"] == best
    assert report["best_means"] == f"best = {word} value of max(abs(Y_L1))" and report["unit"] == "N"
    text = (out / "report.txt").read_text()
    assert f"best = {word} value of max(abs(Y_L1))" in text and f"with the {word} mean" in text
    # the level values in the factor's unit, scaled with a prefix, and R to 4 significant digits
    assert "K_py [MN/m]" in text and "6.0000" in text and "9.0000" in text and "6.0000 to 9.0000" in text
    row = next(line for line in text.splitlines() if line.startswith("K_py [N/m] "))
    assert row.split()[2:6] == ["20000", "12000", "8000", "1"]
    assert "nominal vehicle (every factor at its default): 15000 N" in text


def test_a_study_of_an_expression_runs_on_the_workers_as_the_run_here(tmp_path, capsys, model):
    """Two cases on two local workers: each record is the expression on the run with the case's K_py."""
    from railsim.cli.main import main

    response = (
        'response = { kind = "expression", name = "Y_over_Q", expr = "max(abs(Y_L1))/mean(Q_L1)", unit = "1", '
        'best = "min", speed_kmh = 300, t_end = 1.0, track_seed = 3 }'
    )
    study = tmp_path / "s.toml"
    study.write_text(STUDY.format(response=response))
    assert (
        main(["study", "run", str(study), "--out", str(tmp_path / "out"), "--workers", "2", "--json", "--quiet"]) == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["computed"] == 3 and out["unit"] == "1" and out["response_name"] == "Y_over_Q"
    fields = load_study(study).response_spec.fields
    for case in out["cases"]:
        assert case["status"] == "ok", case["error"]
        result = simulate_run(model.with_params(K_py=case["params"]["K_py"]), fields)
        result.compute_outputs()
        expected = np.max(np.abs(column(result, "Y_L1"))) / np.mean(column(result, "Q_L1"))
        assert case["response"] == pytest.approx(expected, rel=1e-12)
    assert out["cases"][0]["response"] != out["cases"][1]["response"]  # K_py changes the run


def test_the_command_refuses_an_unknown_signal_before_writing_anything(tmp_path, capsys):
    from railsim.cli.main import main

    response = 'response = { kind = "expression", expr = "max(abs(Y_L9))", unit = "N", best = "min", speed_kmh = 300 }'
    study = tmp_path / "s.toml"
    study.write_text(STUDY.format(response=response))
    assert main(["study", "run", str(study), "--out", str(tmp_path / "out")]) != 0
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and f"{study}: [study] response expr: unknown signal 'Y_L9' (did you mean" in err
    assert not (tmp_path / "out").exists()


def test_a_stopped_run_fails_its_case_with_the_run_s_message():
    """RK4 at 10 ms does not follow the 27-DOF vehicle (its fastest modes need 0.1 ms): the run stops early."""
    text = STUDY.format(response='response = { kind = "yq_max", speed_kmh = 300, t_end = 1.0, dt = 0.01 }')
    study = parse_study(tomllib.loads(text), "s.toml")
    record = run_case(study.as_dict(), study.cases()[0].as_dict())
    assert record["status"] == "failed" and record["response"] is None
    assert record["error"].startswith("RunStopped: the run stopped early (") and "\n" not in record["error"]
    assert math.isfinite(record["wall_s"])
