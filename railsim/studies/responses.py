"""The response of one study case, computed where it runs (a local worker process or a Dask worker).

In: the study's content (``StudySpec.as_dict()``: plain data, so it pickles)
and one case (``Case.as_dict()``).
Out: the case's record, a JSON-ready dict (see :func:`run_case`).  The
compiled vehicle is never pickled: every worker process builds or loads it
from its own cache (``load_vehicle``) once per (aero, contact) and resets its
parameters to the defaults before each case.

Every response has a name, a unit and a direction (:class:`Kind`: is a larger
value better or a smaller one), shown by the report.  Two families:

Critical speeds (``response = "<kind>"``, their ``[study.options]`` in km/h; the
record's unit is km/h, :func:`response` itself returns m/s as the Python API does;
best = highest):

``unsteady_critical_speed``
    :func:`railsim.stability.unsteady.unsteady_critical_speed` (``start_kmh`` 550,
    ``min_kmh`` 150, ``step_kmh`` 25, ``dt`` 1e-4; no steady comparison).
``nonlinear_critical_speed``
    :func:`railsim.stability.critical.nonlinear_critical_speed` by path following
    (``start_kmh``, ``min_kmh``, ``step_kmh``).
``linear_critical_speed``
    :func:`railsim.stability.linear.linear_critical_speed` (``min_kmh`` 100,
    ``max_kmh`` 800: the first range scanned, extended up to ``limit_kmh``,
    default 2000 km/h, when it holds no crossing).

Scalars of one run (``response = { kind = "...", speed_kmh = 300, ... }``: the
vehicle at ``speed_kmh`` on the track ``track``, as ``railsim assess`` runs it;
SI units; best = lowest):

``yq_max``, ``sumy_max``, ``unloading_max``
    The running-safety criteria of :func:`railsim.assessment.safety.safety_quotients`:
    the largest |Y/Q| [1], |sum Y| [N] and dQ/Q0 [1] on the 2 m sliding mean.
``sumy_rms``, ``frame_acc_rms``
    EN 14363 stability (:func:`railsim.assessment.track_stability.track_stability`):
    the largest 100 m sliding rms of sum Y [N] or of the bogie-frame lateral
    acceleration [m/s^2] in the band f0 +- 2 Hz (``f0_hz``; default the dominant
    frequency of sum Y).
``comfort_nmv``
    EN 12299 mean comfort N_MV [1] at the worst floor point
    (:func:`railsim.assessment.comfort.ride_comfort`; ``wb``).
``lyapunov``
    The largest Lyapunov exponent [1/s] (:func:`railsim.analysis.lyapunov.lyapunov_spectrum`,
    ``t_transient``; default the ideal track, as ``railsim lyapunov``).
``expression``
    ``expr`` over the run's output channels, states, ``t`` and parameters
    (:mod:`railsim.studies.expressions`), with its own ``name``, ``unit`` and
    ``best`` (``"min"`` or ``"max"``).

The fields of a run response and their defaults are :data:`RUN_FIELDS` and
each kind's :attr:`Kind.fields`; a run that stops early (flange, wheel lift,
divergence) makes the case failed, with the run's message.
"""

from __future__ import annotations

import math
import os
import platform
import time
import traceback
from dataclasses import dataclass, field

from railsim.errors import InputError
from railsim.model.parameters import MAX_SPEED
from railsim.units import from_kmh, kmh

#: The ``[study.options]`` of every response with their defaults (speeds in km/h, ``dt`` in s): the only keys accepted.
OPTIONS: dict[str, dict[str, float]] = {
    "linear_critical_speed": {"min_kmh": 100.0, "max_kmh": 800.0, "limit_kmh": 2000.0},
    "nonlinear_critical_speed": {"start_kmh": 550.0, "min_kmh": 150.0, "step_kmh": 25.0},
    "unsteady_critical_speed": {"start_kmh": 550.0, "min_kmh": 150.0, "step_kmh": 25.0, "dt": 1e-4},
}

#: The critical speeds: a response named by a string, with [study.options].
CRITICAL_SPEEDS = tuple(OPTIONS)

#: The fields of every run response's table with their defaults (None: required, or absent when not given):
#: the speed [km/h], the simulated time and the RK4 step [s] (20 s and 1e-4 s as ``railsim assess``), the
#: track (``ideal``, a spectrum name such as ``german-low``, or a measured file) with its seed and wavelength
#: band [m], the initial lateral offset of the leading wheelset [mm] and the final window assessed [s] (None:
#: the whole run).
RUN_FIELDS: dict[str, object] = {
    "speed_kmh": None,
    "t_end": 20.0,
    "dt": 1e-4,
    "track": "german-low",
    "track_seed": 1,
    "track_band": "1:120",
    "disturbance_mm": 0.0,
    "window": None,
}
#: Track beyond the distance a run covers [m]: the vehicle's length and the end ramps (as ``--track``).
TRACK_MARGIN_M = 100.0


@dataclass(frozen=True)
class Kind:
    """What a response is: its title, unit [SI, or km/h for a critical speed], direction and fields.

    Attributes
    ----------
    kind : str
        The name in a study file (``response = "..."`` or ``kind = "..."``).
    title : str
        What the number is, for reports (``"largest derailment quotient |Y/Q| ..."``).
    unit : str
        Unit of the recorded value (``""``: given by the study file, for an expression).
    best : str
        ``"max"`` (a larger value is better) or ``"min"``; ``""``: given by the study file.
    fields : dict
        The fields of its table with their defaults (None: required or optional without default).
    """

    kind: str
    title: str
    unit: str
    best: str
    fields: dict = field(default_factory=dict)

    @property
    def simulated(self) -> bool:
        """True for a scalar of one run (not a critical-speed search)."""
        return self.kind not in CRITICAL_SPEEDS


def _run_fields(**extra) -> dict:
    return {**RUN_FIELDS, **extra}


#: Every response kind by name.
KINDS: dict[str, Kind] = {
    k.kind: k
    for k in (
        Kind(
            "unsteady_critical_speed",
            "critical speed under unsteady aerodynamic loads",
            "km/h",
            "max",
            OPTIONS["unsteady_critical_speed"],
        ),
        Kind(
            "nonlinear_critical_speed",
            "nonlinear critical speed (path following)",
            "km/h",
            "max",
            OPTIONS["nonlinear_critical_speed"],
        ),
        Kind("linear_critical_speed", "linear critical speed", "km/h", "max", OPTIONS["linear_critical_speed"]),
        Kind("yq_max", "largest derailment quotient |Y/Q| (2 m sliding mean)", "1", "min", _run_fields()),
        Kind("sumy_max", "largest track-shifting force |sum Y| (2 m sliding mean)", "N", "min", _run_fields()),
        Kind("unloading_max", "largest wheel unloading dQ/Q0 (2 m sliding mean)", "1", "min", _run_fields()),
        Kind("sumy_rms", "largest sum Y 100 m sliding rms (EN 14363 stability)", "N", "min", _run_fields(f0_hz=None)),
        Kind(
            "frame_acc_rms",
            "largest bogie-frame lateral acceleration 100 m sliding rms (EN 14363 stability)",
            "m/s^2",
            "min",
            _run_fields(f0_hz=None),
        ),
        Kind("comfort_nmv", "EN 12299 mean comfort N_MV at the worst floor point", "1", "min", _run_fields(wb="Wb")),
        Kind(
            "lyapunov",
            "largest Lyapunov exponent",
            "1/s",
            "min",
            {
                **{k: v for k, v in RUN_FIELDS.items() if k != "window"},
                "t_end": 40.0,
                "t_transient": 10.0,
                "track": "ideal",
                "disturbance_mm": 3.0,
            },
        ),
        Kind("expression", "", "", "", _run_fields(expr=None, name="expression", unit=None, best=None)),
    )
}
#: The fields an expression requires (besides ``speed_kmh``).
EXPRESSION_REQUIRED = ("expr", "unit", "best")
#: What ``best`` may be, and what it means.
BEST = {"max": "highest", "min": "lowest"}


@dataclass(frozen=True)
class ResponseSpec:
    """A study's response: its kind and the fields of its table (or the [study.options] of a critical speed).

    Build it from a study's content with :func:`response_spec`; the study
    file's checks are in :mod:`railsim.studies.spec`.
    """

    kind: str
    fields: dict = field(default_factory=dict)

    @property
    def info(self) -> Kind:
        """The :class:`Kind` of this response."""
        return KINDS[self.kind]

    @property
    def name(self) -> str:
        """The name in records and reports: the kind, or an expression's ``name``."""
        return str(self.fields.get("name", "expression")) if self.kind == "expression" else self.kind

    @property
    def unit(self) -> str:
        """Unit of the recorded value (km/h for a critical speed, else SI)."""
        return str(self.fields.get("unit", "")) if self.kind == "expression" else self.info.unit

    @property
    def best(self) -> str:
        """``"max"`` when a larger value is better, ``"min"`` otherwise."""
        return str(self.fields.get("best", "min")) if self.kind == "expression" else self.info.best

    @property
    def maximize(self) -> bool:
        """True when a larger value is better."""
        return self.best == "max"

    @property
    def title(self) -> str:
        """What the number is, for reports."""
        return str(self.fields.get("expr", "")) if self.kind == "expression" else self.info.title

    def best_phrase(self) -> str:
        """``"best = highest critical speed"``, ``"best = lowest value of max(abs(Y_L1))"``."""
        what = "value of " + self.title if self.kind == "expression" else self.title.removeprefix("largest ")
        return f"best = {BEST[self.best]} {what}"

    def describe(self) -> str:
        """One line: the response, its unit and, for a run, the speed, track and time."""
        unit = f" [{self.unit}]" if self.unit else ""
        head = f"{self.name}: {self.title}{unit}" if self.kind != "expression" else f"{self.name} = {self.title}{unit}"
        if not self.info.simulated:
            return head
        f = self.fields
        track = f["track"] if f["track"] == "ideal" else f"{f['track']} (seed {f['track_seed']}, {f['track_band']} m)"
        window = "" if f.get("window") is None else f", the last {f['window']:g} s"
        return f"{head}; run at {f['speed_kmh']:g} km/h on track {track}, {f['t_end']:g} s{window}, RK4 {f['dt']:g} s"

    def check_value(self, value: float) -> str | None:
        """Why ``value`` cannot be an ok record's response (None: it can)."""
        top = MAX_CRITICAL_KMH
        if not self.info.simulated:
            ok = 0 < value <= top
            why = f"not a critical speed (a positive number of km/h up to {top:g}, the contact model's range)"
            return None if ok else why
        if not math.isfinite(value):
            return f"not a finite number (the {self.name} of a run)"
        if value < 0 and self.kind in NON_NEGATIVE:
            return f"negative, but the {self.title} is not"
        return None

    def study_value(self) -> str | dict:
        """What a study's content holds: the kind of a critical speed (its options apart), else the table."""
        return self.kind if not self.info.simulated else {"kind": self.kind, **self.fields}


#: The responses that are never negative (magnitudes, rms values, quotients of magnitudes).
NON_NEGATIVE = ("yq_max", "sumy_max", "unloading_max", "sumy_rms", "frame_acc_rms", "comfort_nmv")
#: Highest critical speed a record may hold [km/h]: the model's top speed.
MAX_CRITICAL_KMH = kmh(MAX_SPEED)


def response_spec(study: dict) -> ResponseSpec:
    """The response of a study's content (``StudySpec.as_dict()``, already checked)."""
    value = study["response"]
    if isinstance(value, dict):
        return ResponseSpec(value["kind"], {k: v for k, v in value.items() if k != "kind"})
    return ResponseSpec(value, dict(study.get("options") or {}))


#: Compiled vehicles of this worker process by (aero, contact, track, spec), at their default parameters.
_MODELS: dict = {}


def _vehicle(aero: str, contact: str | None, track: dict | None = None, spec: str | None = None):
    import railsim

    key = (aero, contact, None if track is None else tuple(sorted(track.items())), spec)
    if key not in _MODELS:
        t = None
        if track is not None:
            from railsim.contact.geometry import Track

            t = Track(**track)
        model = railsim.load_vehicle(aero=aero, contact=contact, track=t, **({"spec": spec} if spec else {}))
        _MODELS[key] = model
    return _MODELS[key]


def versions() -> dict[str, str]:
    """Versions of the packages a record depends on."""
    import numpy
    import scipy
    import sympy

    import railsim

    return {
        "railsim": getattr(railsim, "__version__", "unknown"),
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "sympy": sympy.__version__,
    }


def response(model, name: str, options: dict) -> tuple[float | None, dict]:
    """The response ``name`` of ``model`` [m/s] and details (bracket [m/s], notes).

    ``options`` are the study file's ``[study.options]`` (speeds in km/h; the
    others take their defaults from :data:`OPTIONS`).
    """
    if name not in OPTIONS:
        raise InputError(f"unknown response {name!r}")
    options = {**OPTIONS[name], **options}
    if name == "linear_critical_speed":
        from railsim.stability.linear import linear_critical_speed

        c = linear_critical_speed(
            model,
            v_min=from_kmh(options["min_kmh"]),
            v_max=from_kmh(options["max_kmh"]),
            v_limit=from_kmh(options["limit_kmh"]),
        )
        return c.speed, {"frequency_hz": float(c.frequency_hz), "mode": c.mode}
    start = from_kmh(options["start_kmh"])
    lowest = from_kmh(options["min_kmh"])
    step = from_kmh(options["step_kmh"])
    if name == "nonlinear_critical_speed":
        from railsim.stability.critical import nonlinear_critical_speed

        r = nonlinear_critical_speed(
            model, method="path", start=start, lowest=lowest, step=step, linear=False, characterise_attractor=False
        )
        return r.speed, {"notes": r.notes}
    from railsim.stability.unsteady import unsteady_critical_speed  # the last of OPTIONS

    r = unsteady_critical_speed(model, start=start, lowest=lowest, step=step, steady=False, dt=options["dt"])
    details = {
        "bracket": None if r.bracket is None else list(r.bracket),
        "frequency_hz": r.frequency if r.speed is not None else None,
        "notes": r.notes,
    }
    return r.speed, details


def _record_details(details: dict) -> dict:
    """Details in the record's units: a bracket in km/h (``bracket_kmh``)."""
    out = dict(details)
    if "bracket" in out:
        b = out.pop("bracket")
        out["bracket_kmh"] = None if b is None else [kmh(v) for v in b]
    return out


class RunStopped(InputError):
    """The run of a response stopped before its end (flange, wheel lift, divergence): no value for the case."""


#: Synthetic tracks of this worker process by (name, seed, band, length), reused by the cases of a study.
_TRACKS: dict = {}


def track_record(fields: dict, speed: float, t_end: float):
    """The irregularities a run response asks for: None (ideal), a synthetic track or a measured file.

    A synthetic track covers ``speed * t_end`` plus :data:`TRACK_MARGIN_M`, drawn
    from the spectrum named ``fields["track"]`` with its ``track_seed`` and
    ``track_band`` (:func:`railsim.track.synthetic_track`), as ``railsim assess --track`` draws it.

    Parameters
    ----------
    fields : dict
        The response's fields (``track``, ``track_seed``, ``track_band``).
    speed : float
        Speed [m/s].
    t_end : float
        Simulated time [s].
    """
    from railsim.track import read_measured, spectrum_by_name, synthetic_track

    name = str(fields["track"])
    if name == "ideal":
        return None
    try:
        spectrum_by_name(name)
    except InputError:
        return read_measured(name)  # checked to exist by the study file's checks
    key = (name.lower(), int(fields["track_seed"]), str(fields["track_band"]), speed * t_end + TRACK_MARGIN_M)
    if key not in _TRACKS:
        _TRACKS.clear()  # one track at a time: a study's cases share it
        _TRACKS[key] = synthetic_track(key[0], key[3], band=key[2], seed=key[1])
    return _TRACKS[key]


def vehicle_on_track(model, fields: dict):
    """The vehicle of a run response at its speed on its track, and the state its run starts from.

    Returns
    -------
    (VehicleModel, numpy.ndarray)
        ``model`` at ``speed_kmh`` on :func:`track_record`, and its equilibrium with the leading
        wheelset offset by ``disturbance_mm`` (:func:`railsim.stability.equilibrium.initial_state`).
    """
    from railsim.stability.equilibrium import initial_state

    speed = from_kmh(float(fields["speed_kmh"]))
    vehicle = model.with_params(V=speed)
    record = track_record(fields, speed, float(fields["t_end"]))
    if record is not None:
        vehicle = vehicle.with_track(record)
    return vehicle, initial_state(vehicle, disturbance=float(fields["disturbance_mm"]) * 1e-3)


def simulate_run(model, fields: dict):
    """The run of a run response: :func:`vehicle_on_track`, then RK4 to ``t_end`` with 1 ms output rows.

    The rows are those of ``railsim assess`` (:data:`railsim.assessment.on_track.OUTPUT_DT`, or the step
    when it is longer).

    Raises
    ------
    RunStopped
        When the run stops early: the case has no value (a flange contact or wheel lift is
        not a number to compare with the others).
    """
    from railsim.assessment.on_track import OUTPUT_DT
    from railsim.running.simulate import simulate

    vehicle, x0 = vehicle_on_track(model, fields)
    dt = float(fields["dt"])
    result = simulate(vehicle, t_end=float(fields["t_end"]), dt=dt, x0=x0, output_dt=max(OUTPUT_DT, dt))
    if result.status == "interrupted":
        raise KeyboardInterrupt
    if not result.ok:
        raise RunStopped(f"the run stopped early ({result.status}): {result.message}")
    return result


def _criterion(c) -> dict:
    return {"channel": c.channel, "time_s": c.time, "distance_m": c.distance}


def run_response(model, spec: ResponseSpec) -> tuple[float, dict]:
    """The value of a run response (:data:`KINDS`) of ``model`` [SI unit of the response] and details.

    Parameters
    ----------
    model : VehicleModel
        The vehicle with the case's parameters (its speed is set from ``speed_kmh``).
    spec : ResponseSpec
        A response whose kind is a scalar of one run.

    Returns
    -------
    (float, dict)
        The value and details: where it occurred (channel, time [s], distance [m]) and the run's track.
    """
    f = spec.fields
    if spec.kind == "lyapunov":
        from railsim.analysis.lyapunov import lyapunov_spectrum

        vehicle, x0 = vehicle_on_track(model, f)
        res = lyapunov_spectrum(
            vehicle, x0, t_end=float(f["t_end"]), dt=float(f["dt"]), k=1, t_transient=float(f["t_transient"])
        )
        return float(res.exponents[0]), {"track": vehicle.track.description}
    result = simulate_run(model, f)
    window = f.get("window")
    details: dict = {"track": result.attrs.get("track", "")}
    if spec.kind in ("yq_max", "sumy_max", "unloading_max"):
        from railsim.assessment.safety import safety_quotients

        c = safety_quotients(result, window=window).criteria[
            {"yq_max": "Y/Q", "sumy_max": "sumY", "unloading_max": "dQ/Q0"}[spec.kind]
        ]
        return float(c.value), {**details, **_criterion(c), "limit": c.limit}
    if spec.kind in ("sumy_rms", "frame_acc_rms"):
        from railsim.assessment.track_stability import track_stability

        report = track_stability(result, f0=f.get("f0_hz"), window=window)
        rows = report.sum_y if spec.kind == "sumy_rms" else report.frame
        worst = max(rows.values(), key=lambda r: r.value)
        return float(worst.value), {
            **details,
            "channel": worst.channel,
            "distance_m": worst.distance,
            "limit": worst.limit,
            "f0_hz": report.f0,
        }
    if spec.kind == "comfort_nmv":
        from railsim.assessment.comfort import ride_comfort

        report = ride_comfort(result, window=window, wb=str(f["wb"]))
        point, worst = max(report.points.items(), key=lambda kv: kv[1].mean.value)
        return float(worst.mean.value), {**details, "point": point, "notes": list(worst.mean.notes)}
    if spec.kind == "expression":
        from railsim.studies.expressions import SignalExpression

        y = result.compute_outputs() if result.y is None else result.y
        sel = result.window(window)
        series = {"t": result.t[sel]}
        series.update({n: result.x[sel, j] for j, n in enumerate(result.state_names)})
        series.update({n: y[sel, j] for j, n in enumerate(result.output_names)})
        expr = SignalExpression.parse(f["expr"], series=series, scalars=result.params)
        return expr.evaluate(series, result.params), details
    raise InputError(f"unknown response {spec.kind!r}")


def run_case(study: dict, case: dict) -> dict:
    """Compute one case; never raises: a failure is recorded with its error (status ``failed``)."""
    start = time.perf_counter()
    spec = response_spec(study)
    record = {
        **case,
        "response": None,
        "response_name": spec.name,
        "unit": spec.unit,
        "status": "ok",
        "error": None,
        "model_hash": None,
        "versions": {},
        "worker": f"{platform.node()}:{os.getpid()}",
        "details": {},
    }
    try:
        record["versions"] = versions()
        model = _vehicle(study["aero"], study["contact"], study.get("track"), study.get("vehicle_spec"))
        record["model_hash"] = getattr(model, "fingerprint", None)
        model = model.with_params({**study["parameters"], **case["params"]})
        if spec.info.simulated:
            value, details = run_response(model, spec)
        else:
            speed, details = response(model, spec.kind, spec.fields)
            value = None if speed is None else kmh(speed)  # the record's unit: km/h
            details = _record_details(details)
        record["details"] = details
        if value is None:
            record["status"], record["error"] = (
                "failed",
                "no critical speed found: " + "; ".join(details.get("notes") or []),
            )
        else:
            record["response"] = float(value)
    except Exception as exc:  # noqa: BLE001 - a failing case is recorded, the study goes on
        record["status"] = "failed"
        record["error"] = f"{type(exc).__name__}: {exc}".splitlines()[0]
        record["details"] = {"traceback": traceback.format_exc(limit=8)}
    record["wall_s"] = time.perf_counter() - start
    return record
