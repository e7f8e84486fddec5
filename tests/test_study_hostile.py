"""Hostile study files and study directories: each is refused in one line before any case runs.

A study file with a non-physical level, a bad contact name, a bad speed
range, an unknown key, the speed as a factor or more cases than
:data:`~railsim.studies.design.MAX_CASES` is refused by ``railsim study run``
with exit status 3 (2 for a command-line option) and one line naming the
file, the table or factor and the field; no output directory is created.
``railsim study report`` (and a resuming ``study run``) refuses a study
directory whose records are not the study's: a case that is not in the
design, a second record of a case, a response that is not a positive finite
critical speed, a value that is not a number, bytes that are not UTF-8, a
missing field, ``cases/`` replaced by a file; the analysis is then not
rendered.  No test here computes a case: the records are written by hand.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tomllib
from pathlib import Path

import pytest
from cli_helpers import run_main
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from railsim.errors import InputError, UnknownNameError
from railsim.model.parameters import NONNEGATIVE_UNITS, POSITIVE_UNITS
from railsim.studies.analysis import Factor
from railsim.studies.design import MAX_CASES, count_cases
from railsim.studies.runner import run_study
from railsim.studies.spec import MAX_PARAMETER, PAPER_L25, StudyError, StudySpec, load_study, parse_study
from railsim.studies.store import StudyStore

STUDY = """
[study]
design = "full"
response = "{response}"
aero = "{aero}"
{study}
[[factor]]
param = "K_py"
levels = [6.0e6, 9.0e6]
[[factor]]
param = "{param}"
levels = {levels}
"""

#: Analysis files of a study directory: none may be written when its records are refused.
ANALYSIS = ("results.nc", "results.csv", "summary.json", "report.txt", "box_plots.png", "level_means.png")


def study_text(
    *,
    param: str = "C_sy",
    levels: str = "[4.7e4, 7.0e4]",
    study: str = "",
    response: str = "linear_critical_speed",
    aero: str = "steady",
) -> str:
    """A full-factorial study file of K_py and one more factor (``param``, ``levels``)."""
    return STUDY.format(param=param, levels=levels, study=study, response=response, aero=aero)


@pytest.fixture(scope="module")
def units() -> dict[str, str]:
    """The paper vehicle's parameter names and units."""
    import railsim

    model = railsim.load_vehicle(aero="none")
    return {k: model.parameter_info.get(k, {}).get("unit", "") for k in model.param_names}


def refused_by_cli(capsys, tmp_path: Path, text: str, *extra: str, status: int = 3) -> str:
    """Run ``railsim study run`` on ``text``: assert the exit status, one line, and no output directory."""
    f = tmp_path / "s.toml"
    f.write_text(text)
    out = tmp_path / "out"
    rc, stdout, err = run_main(capsys, "study", "run", str(f), "--out", str(out), "--quiet", *extra)
    line = err.strip()
    assert rc == status, (rc, err)
    assert "\n" not in line and line.startswith("railsim study: error: ") and "Traceback" not in err, err
    assert not out.exists()  # refused before any case ran: not even study.json
    assert stdout == ""
    return line


# -- study files ----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("param", "levels", "message"),
    [
        ("M_w", "[2000.0, 0]", "factor 2 levels[1]: M_w=0 [kg]: must be positive"),
        ("M_w", "[0, -5]", "factor 2 levels[0]: M_w=0 [kg]: must be positive"),
        ("K_px", "[0, -5]", "factor 2 levels[1]: K_px=-5 [N/m]: must not be negative"),
        ("I_wz", "[980.0, -1]", "factor 2 levels[1]: I_wz=-1 [kg m^2]: must be positive"),
        ("f_a", "[1.0, 0.0]", "factor 2 levels[1]: f_a=0 [Hz]: must be positive"),
        ("nu", "[0.3, 0.7]", "factor 2 levels[1]: nu=0.7 [1]: Poisson's ratio must lie in [0, 0.5)"),
        ("K_px", "[1e308, 1.7e308]", "factor 2 levels[0]: K_px=1e+308 [N/m]: larger than 1e+15 in SI units"),
        ("C_sy", "[4.7e4, inf]", "factor 2 (C_sy) levels[1]: expected a finite number, got inf"),
        ("C_sy", "[4.7e4, nan]", "factor 2 (C_sy) levels[1]: expected a finite number, got nan"),
    ],
)
def test_a_non_physical_level_is_refused_before_any_case_runs(capsys, tmp_path, param, levels, message):
    line = refused_by_cli(capsys, tmp_path, study_text(param=param, levels=levels))
    assert f"{tmp_path / 's.toml'}: {message}" in line


NEGATIVE = st.floats(max_value=0.0, allow_nan=False) | st.floats(min_value=-1e300, max_value=-1e-300)
HUGE = st.floats(min_value=MAX_PARAMETER * 1.0001, max_value=1.7e308)
BAD_ANY = st.sampled_from([math.nan, math.inf, -math.inf]) | HUGE | HUGE.map(lambda v: -v)


def _parse(levels: list[float], param: str, units: dict[str, str]):
    data = tomllib.loads(study_text())
    data["factor"][1] = {"param": param, "levels": levels}
    return parse_study(data, "s.toml", known_params=units)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_random_non_physical_levels_are_refused_naming_the_level(units, data):
    positive = sorted(k for k, u in units.items() if u in POSITIVE_UNITS)  # masses, inertias, moduli
    nonnegative = sorted(k for k, u in units.items() if u in NONNEGATIVE_UNITS)  # stiffnesses, dampings
    # not factor 1's K_py: a parameter in two factors is refused for that before its levels are looked at
    param = data.draw(st.sampled_from([k for k in positive + nonnegative if k != "K_py"]))
    bad = data.draw(
        (NEGATIVE | BAD_ANY) if param in positive else (NEGATIVE.filter(lambda v: v < 0) | BAD_ANY),
        label="bad level",
    )
    good = data.draw(st.lists(st.floats(min_value=1.0, max_value=1e9), min_size=1, max_size=4), label="good levels")
    k = data.draw(st.integers(0, len(good)))
    levels = [*good[:k], bad, *good[k:]]
    with pytest.raises(StudyError) as err:
        _parse(levels, param, units)
    message = str(err.value)
    assert message.startswith("s.toml: factor 2") and f"levels[{k}]" in message and "\n" not in message, message


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_random_physical_levels_are_accepted(units, data):
    param = data.draw(st.sampled_from(sorted(k for k, u in units.items() if u in POSITIVE_UNITS | NONNEGATIVE_UNITS)))
    levels = data.draw(st.lists(st.floats(min_value=1e-3, max_value=MAX_PARAMETER), min_size=2, max_size=5))
    spec = _parse(levels, param, units)
    assert spec.factors[1].levels == levels and len(spec.cases()) == 2 * len(levels)


def test_fixed_parameters_are_checked_like_levels(capsys, tmp_path):
    line = refused_by_cli(capsys, tmp_path, study_text(study="") + "[parameters]\nM_c = -39600.0\n")
    assert line.endswith("s.toml: [parameters] M_c=-39600 [kg]: must be positive")
    line = refused_by_cli(capsys, tmp_path, study_text() + "[parameters]\nC_sy = 5e4\n")
    assert "s.toml: [parameters] C_sy: also a factor, whose levels set it: give it once" in line


@pytest.mark.parametrize(
    ("contact", "message"),
    [
        ("conical:-1", "[study] contact 'conical:-1': the conicity must be a positive number, got '-1'"),
        ("conical:abc", "[study] contact 'conical:abc': expected conical:<conicity>"),
        ("conical:-1/60E1", "[study] contact 'conical:-1/60E1': contact 'conical:-1': the conicity must be a"),
        ("flanged-cone:0.7", "[study] contact 'flanged-cone:0.7': bad conicity '0.7'"),
        ("/no/such/wheel.prw::60E1", "[study] contact '/no/such/wheel.prw::60E1': /no/such/wheel.prw: no such file"),
        ("", "[study] contact '': expected WHEEL/RAIL"),
    ],
)
def test_a_bad_contact_is_refused_by_the_contact_parser(capsys, tmp_path, contact, message):
    line = refused_by_cli(capsys, tmp_path, study_text(study=f'contact = "{contact}"'))
    assert f"{tmp_path / 's.toml'}: {message}" in line, line


def test_a_bad_contact_on_the_command_line_is_refused(capsys, tmp_path):
    line = refused_by_cli(capsys, tmp_path, study_text(), "--contact", "conical:-1")
    assert line.endswith("--contact 'conical:-1': the conicity must be a positive number, got '-1'")
    line = refused_by_cli(capsys, tmp_path, study_text(), "--wheel", str(tmp_path / "nope.prw"))
    assert "--wheel/--rail" in line and "no such file" in line


@pytest.mark.parametrize(
    ("response", "options", "message"),
    [
        ("linear", "min_kmh = -100", "[study.options] min_kmh = -100: must be a speed in (0, 2000] km/h"),
        ("linear", "min_kmh = 500\nmax_kmh = 300", "[study.options] max_kmh = 300: must be above min_kmh = 500"),
        ("linear", "max_kmh = 50", "max_kmh = 50: must be above min_kmh = 100 (the default)"),
        ("linear", "max_kmh = 900\nlimit_kmh = 850", "limit_kmh = 850: must not be below max_kmh = 900"),
        ("linear", "limit_kmh = 3600", "limit_kmh = 3600: must be a speed in (0, 2000] km/h"),
        ("linear", "max_kmh = nan", "[study.options] max_kmh: expected a finite number, got nan"),
        ("nonlinear", "start_kmh = 100", "min_kmh = 150 (the default): must be below start_kmh = 100"),
        ("nonlinear", "step_kmh = -25", "step_kmh = -25: must be a speed in (0, 2000] km/h"),
        ("nonlinear", "step_kmh = 1e-6", "step_kmh = 1e-06: 4e+08 steps from start_kmh down to min_kmh, more than"),
        ("unsteady", "dt = 0", "[study.options] dt = 0: the RK4 step must lie in [1e-06, 0.01] s"),
        ("unsteady", "dt = 1.0", "dt = 1: the RK4 step must lie in [1e-06, 0.01] s"),
    ],
)
def test_a_bad_speed_range_is_refused(capsys, tmp_path, response, options, message):
    aero = "unsteady" if response == "unsteady" else "steady"
    text = study_text(response=f"{response}_critical_speed", aero=aero, study=f"[study.options]\n{options}")
    line = refused_by_cli(capsys, tmp_path, text)
    assert f"{tmp_path / 's.toml'}: " in line and message in line, line


@settings(max_examples=80, deadline=None)
@given(
    lo=st.floats(min_value=-3000, max_value=3000) | st.just(100.0),
    hi=st.floats(min_value=-3000, max_value=3000) | st.just(800.0),
)
def test_the_linear_speed_range_is_accepted_exactly_when_it_is_physical(lo, hi):
    data = tomllib.loads(study_text())
    data["study"]["options"] = {"min_kmh": lo, "max_kmh": hi}
    physical = 0 < lo < hi <= 2000
    if physical:
        assert parse_study(data, "s.toml").options == {"min_kmh": lo, "max_kmh": hi}
    else:
        with pytest.raises(StudyError, match=r"^s\.toml: \[study\.options\] (min|max)_kmh = "):
            parse_study(data, "s.toml")


@pytest.mark.parametrize(
    ("where", "text", "message"),
    [
        (
            "options",
            "[study.options]\nspeed_kmh = 300",
            "[study.options] speed_kmh: not an option of linear_critical_speed (valid: min_kmh, max_kmh, limit_kmh)",
        ),
        ("options", "[study.options]\ndt = 1e-4", "[study.options] dt: not an option of linear_critical_speed"),
        (
            "study",
            'colour = "red"',
            "[study] colour: unknown field (valid: name, design, response, aero, contact, options)",
        ),
        ("top", "[vehicle]\nmass = 1", "s.toml: vehicle: unknown table (valid: study, parameters, factor)"),
    ],
)
def test_an_unknown_key_is_refused_naming_it_and_the_valid_ones(capsys, tmp_path, where, text, message):
    body = study_text(study=text) if where != "top" else study_text() + text + "\n"
    line = refused_by_cli(capsys, tmp_path, body)
    assert message in line, line
    with pytest.raises(UnknownNameError):  # also a StudyError (InputError): exit status 3
        parse_study(tomllib.loads(body), "s.toml")


def test_an_unknown_factor_field_or_parameter_is_an_unknown_name(capsys, tmp_path):
    body = study_text().replace('param = "C_sy"', 'param = "C_sy"\nlvls = [1, 2]')
    line = refused_by_cli(capsys, tmp_path, body)
    assert "s.toml: factor 2: lvls: unknown field (valid: param, levels, label, unit)" in line
    line = refused_by_cli(capsys, tmp_path, study_text(param="K_nope"))
    assert "s.toml: factor 2 param: unknown parameter 'K_nope'" in line
    with pytest.raises(UnknownNameError):
        parse_study(tomllib.loads(study_text(param="K_nope")), "s.toml", known_params={"K_py", "C_sy"})


def test_the_speed_is_not_a_factor(capsys, tmp_path):
    for levels in ("[100.0, 1000.0]", "[1000.0, 1000.0]"):  # 1000 m/s = 3600 km/h
        line = refused_by_cli(capsys, tmp_path, study_text(param="V", levels=levels))
        assert "s.toml: factor 2 param: the speed V cannot be a factor: the response linear_critical_speed " in line
        assert "searches the speed itself (set its range in [study.options]: min_kmh, max_kmh, limit_kmh)" in line
    line = refused_by_cli(capsys, tmp_path, study_text() + "[parameters]\nV = 150.0\n")
    assert "s.toml: [parameters] V: the speed cannot be fixed" in line
    line = refused_by_cli(capsys, tmp_path, study_text(), "--param", "V=100", status=2)
    assert "--param V=100: the speed V cannot be fixed in a study" in line


def test_command_line_parameters_are_checked(capsys, tmp_path):
    assert refused_by_cli(capsys, tmp_path, study_text(), "--param", "M_w=0").endswith(
        "--param M_w=0 [kg]: must be positive"
    )
    assert "larger than 1e+15" in refused_by_cli(capsys, tmp_path, study_text(), "--param", "K_px=1e300")


def test_a_design_of_too_many_cases_is_refused_with_the_count_and_the_limit():
    data = tomllib.loads(study_text())
    data["factor"] = [{"param": "K_py", "levels": [float(v) for v in range(1, 1_000_001)]}]  # ~20 h of cases
    with pytest.raises(StudyError) as err:
        parse_study(data, "s.toml")
    assert str(err.value) == (
        "s.toml: [study] design: design 'full' has 1,000,000 cases, more than the limit of 10,000: use fewer "
        "factors or levels, or an orthogonal array (L25: 25 cases for up to six factors of five levels)"
    )
    with pytest.raises(InputError, match=r"has about 1e30102 cases, more than the limit of 10,000"):
        count_cases("full", [2] * 100_000)  # counted, never built
    with pytest.raises(InputError) as err:
        count_cases("L" + "9" * 400, [5])  # no primality test of a 200-digit number
    assert str(err.value).startswith(f"design {'L' + '9' * 39!r}... has about 1e399 cases, more than the limit")


def test_an_orthogonal_array_of_too_many_cases_is_refused(capsys, tmp_path):
    levels = "[" + ", ".join(f"{4.7e4 + i:.1f}" for i in range(101)) + "]"
    text = study_text(levels=levels).replace('"full"', '"L10201"')  # p = 101: 10 201 runs
    line = refused_by_cli(capsys, tmp_path, text)
    assert "s.toml: [study] design: design 'L10201' has 10,201 cases, more than the limit of 10,000" in line


@settings(max_examples=40, deadline=None)
@given(st.lists(st.integers(2, 120), min_size=1, max_size=4))
def test_the_case_limit_is_the_product_of_the_level_counts(counts):
    data = tomllib.loads(study_text())
    data["factor"] = [
        {"param": f"K_p{axis}", "levels": [1e6 + k for k in range(n)]} for axis, n in zip("xyz", counts)
    ] + [{"param": "C_sy", "levels": [1e4 + k for k in range(n)]} for n in counts[3:]]
    n = math.prod(counts)
    if n <= MAX_CASES:
        assert len(parse_study(data, "s.toml").cases()) == n
    else:
        with pytest.raises(StudyError, match=f"has {n:,} cases, more than the limit of {MAX_CASES:,}"):
            parse_study(data, "s.toml")


def test_the_paper_study_passes_every_check(units):
    spec = load_study(PAPER_L25, known_params=units)
    assert len(spec.cases()) == 25 and spec.contact == "S1002/60E1"


def test_the_python_api_checks_a_hand_made_study_before_writing(tmp_path):
    spec = StudySpec(
        design="full",
        response="linear_critical_speed",
        aero="steady",
        factors=[Factor("f_a", [1.0, 0.0])],
        contact="conical:0",
        source="api",
    )
    with pytest.raises(StudyError, match=r"^api: factor 1 levels\[1\]: f_a=0: must be positive$"):
        run_study(spec, tmp_path / "out", workers=1, progress=False)
    assert not (tmp_path / "out").exists()


# -- study directories --------------------------------------------------------------------------------------


@pytest.fixture()
def study_dir(tmp_path) -> Path:
    """A study directory of the 2x2 study with every case stored by hand (case 4 failed): nothing computed."""
    f = tmp_path / "s.toml"
    f.write_text(study_text())
    spec = load_study(f)
    store = StudyStore(tmp_path / "out", spec)
    for case in (spec.nominal_case(), *spec.cases()):
        failed = case.number == 4
        store.write(
            {
                **case.as_dict(),
                "response": None if failed else 400.0 + 10 * case.number,
                "response_name": spec.response,
                "unit": "km/h",
                "status": "failed" if failed else "ok",
                "error": "NumericalError: no equilibrium" if failed else None,
                "details": {},
            }
        )
    return tmp_path / "out"


def _record(out: Path, n: int) -> Path:
    return out / "cases" / f"case_{n:03d}.json"


def _edit(n: int, **fields):
    def edit(out: Path) -> None:
        rec = json.loads(_record(out, n).read_text())
        rec.update(fields)
        _record(out, n).write_text(json.dumps(rec))

    return edit


def _drop(n: int, key: str):
    def drop(out: Path) -> None:
        rec = json.loads(_record(out, n).read_text())
        del rec[key]
        _record(out, n).write_text(json.dumps(rec))

    return drop


def _case_999(out: Path) -> None:
    rec = json.loads(_record(out, 1).read_text())
    _record(out, 999).write_text(json.dumps({**rec, "case": 999}))


def _cases_is_a_file(out: Path) -> None:
    shutil.rmtree(out / "cases")
    (out / "cases").write_text("not a directory")


def _study_without(key: str):
    def drop(out: Path) -> None:
        meta = json.loads((out / "study.json").read_text())
        del meta[key]
        (out / "study.json").write_text(json.dumps(meta))

    return drop


def _fifo(out: Path) -> None:
    _record(out, 2).unlink()
    os.mkfifo(_record(out, 2))


TAMPERED = {
    "case 999": (_case_999, "cases/case_999.json: case: 999 is not a case of the study (0 to 4)"),
    "response -1e9": (_edit(2, response=-1e9), "cases/case_002.json: response: -1000000000.0 is not a critical speed"),
    "response NaN": (
        lambda out: _record(out, 2).write_text(_record(out, 2).read_text().replace("420.0", "NaN")),
        "cases/case_002.json: response: nan is not a critical speed (a positive number of km/h up to 2000",
    ),
    "response 1e999": (
        lambda out: _record(out, 2).write_text(_record(out, 2).read_text().replace("420.0", "1e999")),
        "cases/case_002.json: response: inf is not a critical speed",
    ),
    "response of a failed case": (_edit(4, response=1.0), "cases/case_004.json: response: a failed case has none"),
    "duplicate, another name": (
        lambda out: shutil.copy(_record(out, 1), out / "cases" / "case_1.json"),
        "cases/case_1.json: case: the record of case 1 belongs in case_001.json: a second record of the case",
    ),
    "duplicate, another case's file": (
        lambda out: shutil.copy(_record(out, 1), _record(out, 3)),
        "cases/case_003.json: case: the record of case 1 belongs in case_001.json",
    ),
    "cases/ is a file": (_cases_is_a_file, "out/cases: not a directory (the case records of the study are stored"),
    "cases/ is missing": (lambda out: shutil.rmtree(out / "cases"), "out/cases: missing"),
    "response 'fast'": (_edit(3, response="fast"), "cases/case_003.json: response: expected a number, got 'fast'"),
    "param 'fast'": (
        _edit(3, params={"K_py": "fast", "C_sy": 4.7e4}),
        "cases/case_003.json: params.K_py: expected a number, got 'fast'",
    ),
    "param not the level's": (
        _edit(3, params={"K_py": 6.1e6, "C_sy": 4.7e4}),
        "cases/case_003.json: params.K_py: 6100000.0, but case 3 of the design has 9000000.0",
    ),
    "levels not the design's": (_edit(3, levels=[2, 2]), "case_003.json: levels: [2, 2], but case 3 of the design has"),
    "not UTF-8": (
        lambda out: _record(out, 3).write_bytes(b'{"case": 3, "error": "\xff\xfe"}'),
        "cases/case_003.json: not UTF-8 text (byte 22), not a case record",
    ),
    "not JSON": (lambda out: _record(out, 3).write_text('{"case": 3, '), "cases/case_003.json: not valid JSON"),
    "nested": (lambda out: _record(out, 3).write_text("[" * 10**5 + "]" * 10**5), "JSON nested too deeply"),
    "huge integer": (
        lambda out: _record(out, 3).write_text('{"case": 1' + "0" * 5000 + "}"),
        "cases/case_003.json: a number of thousands of digits, not a case record",
    ),
    "a list": (lambda out: _record(out, 3).write_text("[]"), "case_003.json: expected a JSON object (a case record)"),
    "no status": (_drop(3, "status"), "cases/case_003.json: status: missing (a case record has case, levels, params"),
    "status 'done'": (_edit(3, status="done"), "cases/case_003.json: status: expected ok or failed, got 'done'"),
    "no case": (_drop(3, "case"), "cases/case_003.json: case: missing"),
    "case 'three'": (_edit(3, case="three"), "cases/case_003.json: case: expected a case number, got 'three'"),
    "another response": (
        _edit(3, response_name="nonlinear_critical_speed"),
        "case_003.json: response_name: 'nonlinear_critical_speed', but the study's is 'linear_critical_speed'",
    ),
    "a FIFO": (_fifo, "cases/case_002.json: not a regular file (a directory, FIFO or device), not a case record"),
    "no study": (_study_without("study"), "out/study.json: study: missing or not an object"),
    "no fingerprint": (_study_without("fingerprint"), "out/study.json: fingerprint: does not match the study"),
    "study.json edited": (
        lambda out: (out / "study.json").write_text((out / "study.json").read_text().replace("9000000.0", "9.1e6")),
        "out/study.json: fingerprint: does not match the study it holds",
    ),
    "study.json not UTF-8": (
        lambda out: (out / "study.json").write_bytes(b"\xff{}"),
        "out/study.json: not UTF-8 text (byte 0)",
    ),
    "study.json unknown option": (
        lambda out: (out / "study.json").write_text(
            (out / "study.json").read_text().replace('"options": {}', '"options": {"speed": 1}')
        ),
        "out/study.json: [study.options] speed: not an option of linear_critical_speed",
    ),
}


def test_a_study_directory_written_by_hand_reports(capsys, study_dir):
    """The control: the records of the fixture are valid, and the report renders them."""
    rc, out, err = run_main(capsys, "study", "report", str(study_dir), "--json")
    assert rc == 0, err
    report = json.loads(out)
    assert [c["case"] for c in report["cases"]] == [1, 2, 3, 4] and report["nominal"]["response"] == 400.0
    assert [c["status"] for c in report["cases"]] == ["ok", "ok", "ok", "failed"]
    assert all((study_dir / name).is_file() for name in ANALYSIS)


@pytest.mark.parametrize("name", sorted(TAMPERED))
def test_report_refuses_a_record_that_is_not_the_studys(capsys, study_dir, name):
    tamper, message = TAMPERED[name]
    tamper(study_dir)
    rc, out, err = run_main(capsys, "study", "report", str(study_dir))
    line = err.strip()
    assert rc == 3, (rc, err)
    assert "\n" not in line and line.startswith(f"railsim study: error: {study_dir}") and "Traceback" not in err
    assert message in line, line
    assert out == "" and not any((study_dir / f).exists() for f in ANALYSIS)  # nothing rendered


@pytest.mark.parametrize("name", ["case 999", "response -1e9", "duplicate, another name", "response 'fast'"])
def test_a_resumed_run_refuses_a_bad_record_before_computing(capsys, study_dir, name):
    tamper, message = TAMPERED[name]
    _record(study_dir, 4).unlink()  # one case left to compute: it must not be
    tamper(study_dir)
    before = sorted(p.name for p in (study_dir / "cases").iterdir())
    rc, _, err = run_main(
        capsys, "study", "run", str(study_dir.parent / "s.toml"), "--out", str(study_dir), "--quiet", "--workers", "1"
    )
    assert rc == 3 and message in err and err.count("\n") == 1, err
    assert sorted(p.name for p in (study_dir / "cases").iterdir()) == before


@pytest.mark.parametrize("address", ["bogus", "tcp://host", "tcp://host:port"])
def test_a_bad_scheduler_address_is_refused_before_the_directory_is_made(tmp_path, capsys, address):
    from railsim.cli.main import main

    out = tmp_path / "never"
    assert main(["study", "l25", "--out", str(out), "--scheduler", address, "--quiet"]) == 3
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(f"railsim study: error: --scheduler {address!r}: ") and "tcp://HOST:8786" in line
    assert not out.exists()


@pytest.mark.parametrize("cases", ["-1", "99", "", "1" * 400, "1,,2"])
def test_bad_case_numbers_leave_no_study_directory(tmp_path, capsys, cases):
    from railsim.cli.main import main

    out = tmp_path / "never"
    status = main(["study", "l25", "--out", str(out), "--cases", cases, "--quiet"])
    assert status in (2, 3)
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert not out.exists()


def test_a_400_digit_level_and_an_absurd_response_are_refused(tmp_path, capsys):
    from railsim.cli.main import main

    study = tmp_path / "big.toml"
    study.write_text(
        '[study]\ndesign = "full"\nresponse = "linear_critical_speed"\naero = "none"\n'
        f'[[factor]]\nparam = "K_px"\nlevels = [1.0e7, {"9" * 400}]\n'
    )
    assert main(["study", "run", str(study), "--out", str(tmp_path / "out"), "--quiet"]) == 3
    assert "too large for a finite number" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
