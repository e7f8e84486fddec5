"""The output directory of a study: one JSON file per finished case, written atomically, read back on a rerun.

Layout of DIR::

    study.json            the study's content and fingerprint (a rerun must match it)
    cases/case_007.json   one record per finished case (ok or failed), see railsim.studies.responses
    results.nc, results.csv, summary.json, report.txt, box_plots.png, level_means.png   (the analysis)

Every file is written to a temporary name in the same directory, flushed to
disk and renamed over its final name (``os.replace``, atomic on POSIX), so a
killed run leaves either the whole record or none; leftover temporaries are
removed when a study opens the directory and are never read as results.

Every record read back (by a rerun or by ``railsim study report``) is checked
against the study's design (:func:`check_record`): one line naming the record's
file and field for a case that is not in the design, a second record of a case,
a response that is not a positive finite critical speed, a missing field.
"""

from __future__ import annotations

import json
import math
import stat
from pathlib import Path

from railsim.atomic import TMP_PREFIX, atomic_write
from railsim.jsonout import dumps
from railsim.studies.responses import ResponseSpec
from railsim.studies.spec import Case, StudyError, StudySpec, spec_from_meta

CASES = "cases"
#: Largest case record [bytes] (a record is about 2 kB; a failed one carries a short traceback).
MAX_RECORD_BYTES = 1 << 20
#: Largest ``study.json`` [bytes] (the study's content: its factors and levels).
MAX_META_BYTES = 64 << 20
#: The fields every case record has (see :func:`railsim.studies.responses.run_case`).
RECORD_FIELDS = ("case", "levels", "params", "response", "status", "error")
#: The statuses of a record.
STATUSES = ("ok", "failed")


def case_path(out: Path, number: int) -> Path:
    return Path(out) / CASES / f"case_{number:03d}.json"


def _show(value, limit: int = 40) -> str:
    """``repr(value)`` for a message, cut after ``limit`` characters."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + "..."


def read_json(path: Path, limit: int, what: str):
    """The parsed JSON of the regular file ``path`` of at most ``limit`` bytes.

    Raises
    ------
    StudyError
        One line naming ``path``: not a regular file (a directory, a FIFO),
        too large, unreadable, not UTF-8, not JSON, or nested too deeply.
    """
    try:
        info = path.stat()
        if not stat.S_ISREG(info.st_mode):
            raise StudyError(f"{path}: not a regular file (a directory, FIFO or device), not {what}")
        if info.st_size > limit:
            raise StudyError(f"{path}: larger than {limit} bytes ({info.st_size}), not {what}")
        return json.loads(path.read_bytes().decode("utf-8"))
    except OSError as exc:
        raise StudyError(f"{path}: cannot read ({exc.strerror or exc})") from None
    except UnicodeDecodeError as exc:
        raise StudyError(f"{path}: not UTF-8 text (byte {exc.start}), not {what}") from None
    except json.JSONDecodeError as exc:
        raise StudyError(
            f"{path}: not valid JSON ({exc.msg}, line {exc.lineno} column {exc.colno}), not {what}"
        ) from None
    except RecursionError:
        raise StudyError(f"{path}: JSON nested too deeply, not {what}") from None
    except ValueError as exc:  # the one left: an integer of thousands of digits (int_max_str_digits)
        if isinstance(exc, StudyError):
            raise
        raise StudyError(f"{path}: a number of thousands of digits, not {what}") from None


def _number(value, path: Path, field: str) -> float:
    """A record's number (not a bool, a string or null), as a float."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise StudyError(f"{path}: {field}: expected a number, got {_show(value)}")
    try:
        return float(value)
    except OverflowError:  # an integer of hundreds of digits
        raise StudyError(f"{path}: {field}: {_show(value)} is too large for a number") from None


def check_record(path: Path, record, cases: dict[int, Case], response: str | ResponseSpec) -> int:
    """Check a stored case record against the study's design; return its case number.

    Parameters
    ----------
    path : Path
        The record's file, first in every message.
    record : object
        Its parsed JSON.
    cases : dict
        The study's cases by number (0, the nominal vehicle, and the design's 1 … N).
    response : str or ResponseSpec
        The study's response (a critical speed's name alone, or the response with its name and unit).

    Raises
    ------
    StudyError
        One line naming the file and the field: a missing field, a case not
        in the design or stored under another case's file name (a second
        record of a case), levels or parameter values that are not the
        design's, a status other than ok or failed, an ok response that the
        study's cannot be (a critical speed not a positive finite number of
        km/h, a run's value not finite, a negative magnitude), a failed one
        that is not null, another response or unit.
    """
    spec = response if isinstance(response, ResponseSpec) else ResponseSpec(response)
    if not isinstance(record, dict):
        raise StudyError(f"{path}: expected a JSON object (a case record), got {type(record).__name__}")
    for key in RECORD_FIELDS:
        if key not in record:
            raise StudyError(f"{path}: {key}: missing (a case record has {', '.join(RECORD_FIELDS)})")
    n = record["case"]
    if isinstance(n, bool) or not isinstance(n, int):
        raise StudyError(f"{path}: case: expected a case number, got {_show(n)}")
    if n not in cases:
        raise StudyError(f"{path}: case: {_show(n)} is not a case of the study (0 to {max(cases)})")
    if path.name != case_path(Path(), n).name:
        raise StudyError(
            f"{path}: case: the record of case {n} belongs in {case_path(Path(), n).name}: a second record of "
            "the case or a renamed file; remove it"
        )
    case = cases[n]
    if record["levels"] != list(case.levels):
        raise StudyError(
            f"{path}: levels: {_show(record['levels'])}, but case {n} of the design has {list(case.levels)}"
        )
    params = record["params"]
    if not isinstance(params, dict) or sorted(params) != sorted(case.params):
        names = ", ".join(case.params) or "none"
        raise StudyError(f"{path}: params: {_show(params)}, but the parameters of case {n} are {names}")
    for name, want in case.params.items():
        value = _number(params[name], path, f"params.{name}")
        if not math.isclose(value, want, rel_tol=1e-12):
            raise StudyError(f"{path}: params.{name}: {value!r}, but case {n} of the design has {want!r}")
    status = record["status"]
    if not isinstance(status, str) or status not in STATUSES:
        raise StudyError(f"{path}: status: expected {' or '.join(STATUSES)}, got {_show(status)}")
    value = record["response"]
    if status == "ok":
        y = _number(value, path, "response")
        why = spec.check_value(y)
        if why is not None:
            raise StudyError(f"{path}: response: {y!r} is {why}")
    elif value is not None:
        raise StudyError(f"{path}: response: a failed case has none (null), got {_show(value)}")
    if record["error"] is not None and not isinstance(record["error"], str):
        raise StudyError(f"{path}: error: expected a message or null, got {_show(record['error'])}")
    if record.get("response_name", spec.name) != spec.name:
        raise StudyError(f"{path}: response_name: {_show(record['response_name'])}, but the study's is {spec.name!r}")
    if record.get("unit", spec.unit) != spec.unit:
        raise StudyError(f"{path}: unit: {_show(record['unit'])}, but the study's {spec.name} is in {spec.unit!r}")
    return n


class StudyStore:
    """The finished cases of one study in ``out``.

    Opening checks (or writes) ``study.json`` — a directory holding another
    study is refused — and removes temporaries left by a killed run.  Without
    ``spec`` (``railsim study report``) the study is the one ``study.json``
    holds, checked as a study file and against its fingerprint
    (:func:`~railsim.studies.spec.spec_from_meta`).  Every record read is
    checked against the study's design (:func:`check_record`).
    """

    def __init__(self, out: str | Path, spec: StudySpec | None = None) -> None:
        self.out = Path(out)
        meta = self.out / "study.json"
        if spec is None:
            if not meta.exists():
                raise StudyError(f"{self.out}: not a study directory (no study.json)")
            self.meta = read_json(meta, MAX_META_BYTES, "the study.json of railsim study run")
            self.spec = spec_from_meta(self.meta, str(meta))
            self._cases_dir()
            return
        self.spec = spec
        cases = self.out / CASES
        if cases.exists() and not cases.is_dir():
            self._cases_dir()
        try:
            cases.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StudyError(f"{self.out}: cannot create the study directory ({exc.strerror})") from None
        wanted = {
            "fingerprint": spec.fingerprint,
            "name": spec.name,
            "source": spec.source,
            "study": spec.as_dict(),
            "display": [{"param": f.param, "label": f.label, "unit": f.unit} for f in spec.factors],
        }
        if meta.exists():
            have = read_json(meta, MAX_META_BYTES, "the study.json of railsim study run")
            have = have if isinstance(have, dict) else {}
            if have.get("fingerprint") != spec.fingerprint:
                raise StudyError(
                    f"{self.out}: holds the results of a different study ({_source(have)}); use another --out directory"
                )
        else:
            atomic_write(meta, dumps(wanted, indent=2) + "\n")
        self.meta = wanted
        for stale in cases.glob(TMP_PREFIX + "*"):
            stale.unlink(missing_ok=True)

    def _cases_dir(self) -> Path:
        """``out/cases``, refused unless it is a directory."""
        cases = self.out / CASES
        if not cases.is_dir():
            state = "not a directory" if cases.exists() else "missing"
            raise StudyError(f"{cases}: {state} (the case records of the study are stored there)")
        return cases

    def records(self) -> dict[int, dict]:
        """The stored records by case number, each checked against the study's design (:func:`check_record`)."""
        cases = {c.number: c for c in (self.spec.nominal_case(), *self.spec.cases())}
        out = {}
        for p in sorted(self._cases_dir().glob("case_*.json")):
            record = read_json(p, MAX_RECORD_BYTES, "a case record")
            out[check_record(p, record, cases, self.spec.response_spec)] = record
        return out

    def write(self, record: dict) -> Path:
        """Store one finished case atomically."""
        return atomic_write(case_path(self.out, int(record["case"])), dumps(record, indent=1) + "\n")


def _source(meta: dict) -> str:
    source = meta.get("source")
    return source if isinstance(source, str) and source else "unknown"
