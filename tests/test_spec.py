"""Topology specs: the format is general, and bad specs fail with one clear line."""

from __future__ import annotations

import os
import re
import warnings
from pathlib import Path

import pytest
from conftest import SPECS

from modelgen.derive import derive
from modelgen.spec import SpecError, SpecWarning, load_spec
from modelgen.spec_types import MAX_NAME_LENGTH, MAX_SPEC_BYTES

SMALL = SPECS / "single_wheelset.toml"
PAPER = SPECS / "paper.toml"


def test_paper_vehicle_spec_expands_its_families():
    spec = load_spec(SPECS / "paper.toml")
    assert list(spec.bodies) == ["w1", "w2", "w3", "w4", "f1", "f2", "c"]
    kinds = [e.kind for e in spec.elements]
    assert kinds.count("spring_damper") == 3 * 8 + 3 * 4  # primary x/y/z per wheel, secondary per side
    assert kinds.count("series_damper") == 8
    assert kinds.count("wheel_rail_contact") == 4
    names = {e.name for e in spec.elements}
    assert {"F_xfL1", "F_zfR4", "F_ytL2", "F_yhxR2", "F_sxL1", "F_yzd2"} <= names


def test_second_spec_single_wheelset_derives():
    d = derive(load_spec(SMALL))
    assert [s.name for s in d.states] == ["y_w", "psi_w", "beta_w", "dy_w", "dpsi_w", "dbeta_w"]
    assert len(d.equations) == 3


def _variant(tmp_path: Path, old: str, new: str, source: Path = SMALL) -> Path:
    text = source.read_text()
    assert old in text, old
    p = tmp_path / ("bad_wheelset.toml" if source == SMALL else "bad_paper.toml")
    p.write_text(text.replace(old, new, 1))
    return p


def _top_level(tmp_path: Path, section: str, value: str, source: Path = SMALL) -> Path:
    """The spec with every ``[[section]]`` / ``[section]`` block removed and ``section = value`` at the top."""
    out, skipping = [], False
    for line in source.read_text().splitlines():
        header = re.fullmatch(r"\[\[?([A-Za-z_]+)\]\]?", line.strip())
        if header:
            skipping = header.group(1) == section
        if not skipping:
            out.append(line)
    p = tmp_path / ("bad_wheelset.toml" if source == SMALL else "bad_paper.toml")
    p.write_text(f"{section} = {value}\n" + "\n".join(out) + "\n")
    return p


def _error(path: Path, *, derived: bool = False) -> str:
    with pytest.raises(SpecError) as err:
        spec = load_spec(path)
        if derived:
            derive(spec)
    msg = str(err.value)
    assert "\n" not in msg, msg
    return msg


@pytest.mark.parametrize(
    "old, new, expected",
    [
        (
            'to = { body = "ground", at = ["0", "-pm*d_w", "0"] }\naxis = "x"',
            'to = { body = "grund", at = ["0", "-pm*d_w", "0"] }\naxis = "x"',
            "bad_wheelset.toml: element 'F_xL', field 'to.body': unknown body 'grund'",
        ),
        ('axis = "x"', 'axis = "q"', "bad_wheelset.toml: element 'F_xL', field 'axis': unknown axis 'q'"),
        (
            'stiffness = "K_x"',
            'stiffness = "K_xx"',
            "bad_wheelset.toml: element 'F_xL', field 'stiffness': unknown symbol 'K_xx'",
        ),
        (
            'preload = "W/2"',
            "preload = \"__import__('os').system('true')\"",
            "bad_wheelset.toml: element 'F_zL', field 'preload'",
        ),
        (
            'dofs = ["y", "psi", "beta"]',
            'dofs = ["y", "yaw", "beta"]',
            "bad_wheelset.toml: body 'w', field 'dofs': unknown coordinate 'yaw'",
        ),
        (
            'moment = { z = "-I_wy*dphi_w*(dbeta_w - V/r_0)" }',
            'moment = { z = "-I_wy*dphi_q" }',
            "bad_wheelset.toml: element 'gyro', field 'moment.z': unknown symbol 'dphi_q'",
        ),
        (
            'kind = "wheel_rail_contact"',
            'kind = "wheel_rail_kontakt"',
            "bad_wheelset.toml: element #4 (contact), field 'kind': must be one of",
        ),
    ],
)
def test_bad_spec_fails_with_one_line_naming_file_element_field(tmp_path, old, new, expected):
    msg = _error(_variant(tmp_path, old, new), derived=True)
    assert msg.startswith(expected), msg


def test_bodies_declare_their_roles_and_bogies():
    spec = load_spec(PAPER)
    roles = {b.name: (b.role, b.bogie) for b in spec.bodies.values()}
    assert roles == {
        "w1": ("wheelset", "f1"),
        "w2": ("wheelset", "f1"),
        "w3": ("wheelset", "f2"),
        "w4": ("wheelset", "f2"),
        "f1": ("frame", None),
        "f2": ("frame", None),
        "c": ("car_body", None),
    }
    assert load_spec(SMALL).bodies["ground"].role == "fixed"  # a body without DOFs


@pytest.mark.parametrize(
    "old, new, expected",
    [
        (
            'role = "frame"\n',
            "",
            "bad_paper.toml: body 'f1': field 'role' is missing (one of wheelset, frame, car_body)",
        ),
        ('role = "car_body"', 'role = "carbody"', "bad_paper.toml: body 'c', field 'role': 'carbody' is not one of"),
        (
            'role = "car_body"',
            'role = "fixed"',
            "bad_paper.toml: body 'c', field 'role': 'fixed' but the body has DOFs",
        ),
        (
            'bogie = "f{n}"',
            'bogie = "c"',
            "bad_paper.toml: body 'w1', field 'bogie': 'c' is not a body of role 'frame'",
        ),
        ('bogie = "f{n}"', 'bogie = "f{i}"', "bad_paper.toml: body 'w3', field 'bogie': 'f3' is not a body of role"),
        ('role = "frame"', 'role = "frame"\nbogie = "f1"', "bad_paper.toml: body 'f1', field 'bogie': only a wheelset"),
        (
            'role = "wheelset"',
            'role = "frame"',
            "bad_paper.toml: body 'w1', field 'bogie': only a wheelset names its bogie",
        ),
    ],
)
def test_bad_roles_fail_in_one_line(tmp_path, old, new, expected):
    msg = _error(_variant(tmp_path, old, new, source=PAPER))
    assert msg.startswith(expected), msg


def test_a_contact_on_a_body_that_is_not_a_wheelset_is_refused(tmp_path):
    msg = _error(_variant(tmp_path, 'role = "wheelset"', 'role = "car_body"'))
    assert msg.startswith("bad_wheelset.toml: element 'contact', field 'wheelset': body 'w' has role 'car_body'"), msg


# -- 1. {index} fields are a plain substitution of the family's index variables ---------------

FAMILY_NAME = 'name = "F_y{side}"'


@pytest.mark.parametrize(
    "old, new, expected",
    [
        (
            FAMILY_NAME,
            'name = "F_y{pm.foo}"',
            "element #2 (F_y{pm.foo}), field 'name': '{pm.foo}' is not an index field in 'F_y{pm.foo}': "
            "write {name} with an index variable (side, pm)",
        ),
        (FAMILY_NAME, 'name = "F_y{0}"', "element #2 (F_y{0}), field 'name': '{0}' is not an index field"),
        (FAMILY_NAME, 'name = "F_y{}"', "element #2 (F_y{}), field 'name': '{}' is not an index field"),
        (
            FAMILY_NAME,
            'name = "F_y{side.__class__.__name__}"',
            "field 'name': '{side.__class__.__name__}' is not an index field",
        ),
        (FAMILY_NAME, 'name = "F_y{pm[0]}"', "field 'name': '{pm[0]}' is not an index field"),
        (
            FAMILY_NAME,
            'name = "F_y{sid}"',
            "field 'name': unknown index variable {sid} in 'F_y{sid}' (index variables:",
        ),
        (FAMILY_NAME, 'name = "F_y{side"', "field 'name': unbalanced '{' at column 4 in 'F_y{side'"),
        (FAMILY_NAME, 'name = "F_y}{side}"', "field 'name': unbalanced '}' at column 4 in 'F_y}{side}'"),
        (FAMILY_NAME, 'name = "F_y{{side}}"', "field 'name': unbalanced '{' at column 4"),
        ('stiffness = "K_y"', 'stiffness = "K_y*{side!r}"', "element 'F_yL', field 'stiffness': '{side!r}' is not"),
        (
            'label = "lateral spring, {side}"',
            'label = "lateral {side:>9}"',
            "element 'F_yL', field 'label': '{side:>9}'",
        ),
        (
            'moment = { z = "-I_wy*dphi_w*(dbeta_w - V/r_0)" }',
            'moment = { z = "-I_wy*{" }',
            "element 'gyro', field 'moment.z': unbalanced '{' at column 7 in '-I_wy*{'",
        ),
        (
            'moment = { z = "-I_wy*dphi_w*(dbeta_w - V/r_0)" }',
            'moment = { z = "-I_wy*{pm.__class__}" }',
            "element 'gyro', field 'moment.z': '{pm.__class__}' is not an index field in '-I_wy*{pm.__class__}': "
            "write {name} with an index variable (none: there is no 'over' here)",
        ),
        (
            'over = { side = ["L", "R"], pm = [1, -1] }\nfrom = { body = "ground"',
            'over = { side = ["L", "{pm.real}"], pm = [1, -1] }\nfrom = { body = "ground"',
            "element #2 (F_y{side}), field 'over.side': index value '{pm.real}' must be printable, without braces",
        ),
    ],
)
def test_index_fields_are_substituted_not_formatted(tmp_path, old, new, expected):
    msg = _error(_variant(tmp_path, old, new), derived=True)
    assert msg.startswith("bad_wheelset.toml: element "), msg
    assert expected in msg, msg


def test_index_fields_in_the_paper_vehicle(tmp_path):
    path = _variant(tmp_path, 'name = "F_yf{side}{i}"', 'name = "F_yf{side.__class__.__name__}{i}"', PAPER)
    msg = _error(path)
    assert msg.startswith("bad_paper.toml: element #2 (F_yf{side.__class__.__name__}{i}), field 'name': "), msg
    assert "(i, n, ix, side, pm)" in msg


# -- 2. TOML types are checked per field ------------------------------------------------------


@pytest.mark.parametrize(
    "section, value, expected",
    [
        ("body", "5", "section 'body': must be an array of tables ([[body]] blocks), got an integer"),
        ("body", '["w"]', "section 'body': must be an array of tables ([[body]] blocks), got an array of other"),
        ("parameters", "5", "[parameters]: must be a table, got an integer"),
        ("element", '"x"', "section 'element': must be an array of tables ([[element]] blocks), got a string"),
        ("model", '"m"', "[model]: must be a table, got a string"),
        ("gravity", "9.81", "[gravity]: must be a table, got a float"),
        ("table", "true", "section 'table': must be an array of tables ([[table]] blocks), got a boolean"),
        ("quantity", "{ a = 1 }", "section 'quantity': must be an array of tables"),
    ],
)
def test_wrong_section_types(tmp_path, section, value, expected):
    msg = _error(_top_level(tmp_path, section, value))
    assert msg.startswith("bad_wheelset.toml: " + expected), msg


@pytest.mark.parametrize(
    "old, new, expected",
    [
        ('dofs = ["y", "psi", "beta"]', "dofs = 5", "body 'w', field 'dofs': must be an array of strings, got an int"),
        ('dofs = ["y", "psi", "beta"]', 'dofs = ["y", 5]', "body 'w', field 'dofs': must be an array of strings"),
        ('inertia = { x = "I_wx", y = "I_wy", z = "I_wz" }', "inertia = 3", "body 'w', field 'inertia': must be a tab"),
        ('mass = "M_w"', "mass = [1]", "body 'w', field 'mass': expected a number or an expression, got an array"),
        ('name = "w"', "name = 5", "body #2 (?), field 'name': must be a string, got an integer"),
        ('name = "w"\nlabel', 'name = "w"\nover = 5\nlabel', "body #2 (w), field 'over': each group must be a non-emp"),
        ('spin = "beta"', "spin = 1", "body 'w', field 'spin': 1 is not one of its DOFs"),
        ("K_y = { value = 1.0e6,", 'K_y = { value = "big",', "parameter 'K_y', field 'value': must be a finite number"),
        ('unit = "kg",', "unit = 1,", "parameter 'M_w', field 'unit': must be a string, got an integer"),
        ("M_w = {", "M_w = 5\nM_x = {", "parameter 'M_w': must be a table { value = ..., unit = ... }, got an integer"),
        ('axis = "x"', "axis = 1", "element 'F_xL', field 'axis': unknown axis 1"),
        ('stiffness = "K_x"', "stiffness = true", "element 'F_xL', field 'stiffness': expected a number or an expr"),
        ('stiffness = "K_x"', "stiffness = 2024-01-01", "element 'F_xL', field 'stiffness': expected a number or an"),
        (
            'from = { body = "w", at = ["0", "-pm*d_w", "0"], bearing = true }\nto = { body = "ground", at = ["0", '
            '"-pm*d_w", "0"] }\naxis = "x"',
            'from = 5\nto = { body = "ground", at = ["0", "-pm*d_w", "0"] }\naxis = "x"',
            "element 'F_xL', field 'from': must be a table with 'body' and 'at', got an integer",
        ),
        ('at = ["0", "-pm*d_w", "0"], bearing', "at = 5, bearing", "element 'F_xL', field 'from.at': must be a list"),
        ('body = "w", at', "body = 1, at", "element 'F_xL', field 'from.body': must name a body, got an integer"),
        (
            'moment = { z = "-I_wy*dphi_w*(dbeta_w - V/r_0)" }',
            "moment = 7",
            "element 'gyro', field 'moment': must be a",
        ),
        ('table = "contact"', "table = 1", "element 'contact', field 'table': unknown table 1"),
        ('name = "contact"\nkind', "name = 1\nkind", "table #1 (?), field 'name': must be a string, got an integer"),
        ('name = "G"', "name = 1", "quantity #1 (?), field 'name': must be a string, got an integer"),
        ('value = "E_mod/(2*(1 + nu))"', "value = [1]", "quantity 'G', field 'value': expected a number or an expr"),
        ('title = "Single', 'title = 1\ndescription = "Single', "[model], field 'title': must be a string, got an int"),
        ('[gravity]\ng = "g"', '[gravity]\ng = "g"\nh = 1', "[gravity]: unknown field 'h'"),
        ('kind = "contact"', 'kind = "contact"\nx = [1, 2]', "table 'contact': unknown field 'x' for kind 'contact'"),
        ('preload = "W/2"', 'preload = "W/2"\npreload2 = 1', "element 'F_zL': unknown field 'preload2' for kind 'spr"),
        (
            '[[element]]\nkind = "spring_damper"\nname = "F_x',
            '[bogus]\n[[element]]\nkind = "spring_damper"\nname = "F_x',
            "top level: unknown section 'bogus' (sections: model, parameters",
        ),
    ],
)
def test_wrong_field_types(tmp_path, old, new, expected):
    msg = _error(_variant(tmp_path, old, new), derived=True)
    assert msg.startswith("bad_wheelset.toml: " + expected), msg


def test_pwl_table_with_a_string(tmp_path):
    msg = _error(_variant(tmp_path, "x = [0.0, 0.15, 0.3]", 'x = ["a", 1, 2]', PAPER))
    assert msg == "bad_paper.toml: table 'lateral_damper', field 'x[0]': must be a finite number, got a string 'a'"


def test_correction_fields(tmp_path):
    path = _variant(tmp_path, 'equation = "A.11"\nbody = "w1"', 'equation = "A.11"\nbody = "w9"', PAPER)
    assert _error(path) == "bad_paper.toml: correction #2, field 'body': unknown body 'w9'"
    path = _variant(tmp_path, 'equation = "A.1"\ntext', "equation = 1.1\ntext", PAPER)
    assert _error(path) == "bad_paper.toml: correction #1, field 'equation': must be a string, got a float"


# -- 3. masses and inertias > 0, stiffness and damping >= 0 unless signed, finite values ------


@pytest.mark.parametrize(
    "old, new, expected",
    [
        ('mass = "M_w"', "mass = 0", "body 'w', field 'mass': must be > 0, got 0"),
        ('mass = "M_w"', "mass = -5.0", "body 'w', field 'mass': must be > 0, got -5.0"),
        ('mass = "M_w"', 'mass = "M_w - 2000"', "body 'w', field 'mass': must be > 0, but 'M_w - 2000' is -113"),
        ("M_w = { value = 1887.0,", "M_w = { value = 0.0,", "body 'w', field 'mass': must be > 0, but 'M_w' is 0"),
        ("M_w = { value = 1887.0,", "M_w = { value = -1.0,", "body 'w', field 'mass': must be > 0, but 'M_w' is -1"),
        ('mass = "M_w"', 'mass = "M_w*t"', "body 'w', field 'mass': must be a constant of numbers and parameters"),
        ('mass = "M_w"', 'mass = "sqrt(-M_w)"', "body 'w', field 'mass': must be > 0, but 'sqrt(-M_w)' is nan"),
        (
            "I_wz = { value = 1000.0,",
            "I_wz = { value = 0,",
            "body 'w', field 'inertia.z': must be > 0, but 'I_wz' is 0",
        ),
        ("mass = 0", "mass = -1", "body 'ground', field 'mass': must be >= 0, got -1"),
        (
            "K_y = { value = 1.0e6,",
            "K_y = { value = -1.0e6,",
            "element 'F_yL', field 'stiffness': must be >= 0, but 'K_y' is -1e+06 (declare its parameter signed = "
            "true to allow this)",
        ),
        ("C_y = { value = 0.0,", "C_y = { value = -1.0,", "element 'F_yL', field 'damping': must be >= 0, but 'C_y'"),
        ('stiffness = "K_y"', "stiffness = -1", "element 'F_yL', field 'stiffness': must be >= 0, got -1 (use a par"),
        ('stiffness = "K_y"', 'stiffness = "exp(K_y)"', "element 'F_yL', field 'stiffness': 'exp(K_y)' is not finite"),
        (
            "K_y = { value = 1.0e6,",
            "K_y = { value = nan,",
            "parameter 'K_y', field 'value': must be a finite number, go",
        ),
        ("K_y = { value = 1.0e6,", "K_y = { value = inf,", "parameter 'K_y', field 'value': must be a finite number"),
        ("K_y = { value = 1.0e6,", "K_y = { value = -inf,", "parameter 'K_y', field 'value': must be a finite number"),
        ('preload = "W/2"', "preload = nan", "element 'F_zL', field 'preload': must be a finite number, got nan"),
        (
            'moment = { z = "-I_wy*dphi_w*(dbeta_w - V/r_0)" }',
            "moment = { z = inf }",
            "element 'gyro', field 'moment.z'",
        ),
    ],
)
def test_physical_signs_and_finite_values(tmp_path, old, new, expected):
    msg = _error(_variant(tmp_path, old, new))
    assert msg.startswith("bad_wheelset.toml: " + expected), msg


def test_signed_parameter_allows_negative_stiffness(tmp_path):
    spec = load_spec(_variant(tmp_path, "K_y = { value = 1.0e6,", "K_y = { value = -1.0e6, signed = true,"))
    assert spec.parameters["K_y"].signed and spec.parameters["K_y"].value == -1.0e6
    assert not spec.parameters["K_x"].signed


def test_fixed_frame_may_have_zero_mass():
    assert load_spec(SMALL).bodies["ground"].mass == 0


# -- 4. names: full match, no trailing newline, at most 64 characters --------------------------


@pytest.mark.parametrize(
    "old, new, expected",
    [
        (
            'name = "single_wheelset"',
            'name = "single_wheelset\\n"',
            "[model], field 'name': 'single_wheelset\\n' must be",
        ),
        ('name = "single_wheelset"', 'name = "x' + "a" * 300 + '"', "[model], field 'name': longer than 64 characters"),
        ('name = "single_wheelset"', 'name = "import"', "[model], field 'name': 'import' is a Python keyword"),
        ('name = "single_wheelset"', 'name = "1st"', "[model], field 'name': '1st' must be an identifier"),
        ("K_x = {", '"K_x\\n" = { value = 1 }\nK_x = {', "parameter 'K_x\\n': the name must be an identifier"),
        ("K_x = {", "K" + "x" * 300 + " = { value = 1 }\nK_x = {", "parameter 'Kxxxxxxxxxx"),
        ('name = "w"', 'name = "w\\n"', "body #2 (w), field 'name': 'w\\n' must be letters and digits"),
        ('name = "w"', 'name = "w_1"', "body #2 (w_1), field 'name': 'w_1' must be letters and digits"),
        ('name = "F_y{side}"', 'name = "F_y{side}\\n"', "element #2 (F_y{side}), field 'name': 'F_yL\\n' must be an"),
        ('name = "F_y{side}"', 'name = "F' + "y" * 70 + '"', "element #2 (Fyyyy"),
        ('name = "G"', 'name = "G\\n"', "quantity #1 (G), field 'name': 'G\\n' must be an identifier"),
    ],
)
def test_names_are_checked_whole_and_short(tmp_path, old, new, expected):
    msg = _error(_variant(tmp_path, old, new))
    assert msg.startswith("bad_wheelset.toml: " + expected), msg
    assert len(msg) < 400


def test_long_names_are_reported_not_used_as_file_names(tmp_path):
    msg = _error(_variant(tmp_path, "K_x = {", "K" + "x" * 300 + " = { value = 1 }\nK_x = {"))
    assert msg.endswith(f"the name is longer than {MAX_NAME_LENGTH} characters (301)")
    msg = _error(_variant(tmp_path, 'name = "F_y{side}"', 'name = "F' + "y" * 70 + '"'))
    assert msg.endswith(f"field 'name': longer than {MAX_NAME_LENGTH} characters (71)")


def test_contact_suffix_is_an_identifier_part(tmp_path):
    msg = _error(_variant(tmp_path, 'table = "contact"', 'table = "contact"\nsuffix = "a b"'))
    assert msg == "bad_wheelset.toml: element 'contact', field 'suffix': 'a b' must be a few letters, digits or '_'"


# -- 5. files: missing, directory, not UTF-8, not TOML, too large -----------------------------


def test_not_toml_and_missing_file(tmp_path):
    bad = tmp_path / "x.toml"
    bad.write_text("[model\nname=")
    with pytest.raises(SpecError, match=r"^x.toml: not valid TOML \(.*\(at line 1, column 7\)\)$"):
        load_spec(bad)
    missing = tmp_path / "missing.toml"
    with pytest.raises(SpecError, match=f"^{re.escape(str(missing))}: no such file$"):
        load_spec(missing)
    with pytest.raises(SpecError, match=f"^{re.escape(str(missing))}/x.toml: no such file$"):
        load_spec(missing / "x.toml")
    with pytest.raises(SpecError, match=f"^{re.escape(str(bad))}/x.toml: no such file$"):
        load_spec(bad / "x.toml")


@pytest.mark.parametrize(
    "text, expected",
    [
        ("a = " + "9" * 5000, "not valid TOML (a number has too many digits)"),
        ("a = " + "[" * 100_000 + "]" * 100_000, "not valid TOML (arrays or tables nested too deeply)"),
        ("a = " + "{b=" * 5000 + "1" + "}" * 5000, "not valid TOML (arrays or tables nested too deeply)"),
    ],
)
def test_toml_the_parser_chokes_on(tmp_path, text, expected):
    path = tmp_path / "x.toml"
    path.write_text(text)
    assert _error(path) == "x.toml: " + expected


def test_directory_device_and_large_file(tmp_path):
    with pytest.raises(SpecError, match=f"^{re.escape(str(tmp_path))}: is a directory, not a spec file$"):
        load_spec(tmp_path)
    if os.path.exists("/dev/zero"):
        with pytest.raises(SpecError, match="^/dev/zero: is not a regular file$"):
            load_spec("/dev/zero")
    big = tmp_path / "big.toml"
    big.write_text("# " + "x" * MAX_SPEC_BYTES + "\n")
    with pytest.raises(SpecError, match=f"big.toml: larger than {MAX_SPEC_BYTES} bytes"):
        load_spec(big)


def test_not_utf8(tmp_path):
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(SMALL.read_bytes().replace(b"Single wheelset", b"Single wh\xe9elset"))
    with pytest.raises(SpecError, match=r"^latin1.toml: not UTF-8 \(byte 0xe9 at offset \d+\)$"):
        load_spec(bad)


def test_unreadable_file(tmp_path):
    if os.geteuid() == 0:
        pytest.skip("root reads everything")
    p = tmp_path / "secret.toml"
    p.write_text(SMALL.read_text())
    p.chmod(0)
    with pytest.raises(SpecError, match="secret.toml: cannot read spec"):
        load_spec(p)


# -- 6. booleans are booleans ------------------------------------------------------------------


@pytest.mark.parametrize(
    "old, new, expected",
    [
        ("bearing = true", 'bearing = "no"', "element 'F_xL', field 'from.bearing': must be true or false, got a str"),
        ("bearing = true", "bearing = 0", "element 'F_xL', field 'from.bearing': must be true or false, got an int"),
        ("K_y = { value = 1.0e6,", 'K_y = { value = 1.0e6, signed = "yes",', "parameter 'K_y', field 'signed': must"),
        ("K_y = { value = 1.0e6,", "K_y = { value = 1.0e6, runtime = 1,", "parameter 'K_y', field 'runtime': must be"),
    ],
)
def test_booleans_must_be_booleans(tmp_path, old, new, expected):
    msg = _error(_variant(tmp_path, old, new))
    assert msg.startswith("bad_wheelset.toml: " + expected), msg


# -- 7. reserved names ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["t", "pi", "sin", "atan2", "max", "I", "oo", "nan", "zoo", "S", "N", "O", "Q"])
def test_reserved_parameter_names(tmp_path, name):
    msg = _error(_variant(tmp_path, "W = {", f"{name} = {{ value = 1.0 }}\nW = {{"))
    assert (
        msg == f"bad_wheelset.toml: parameter {name!r}: the name {name!r} is reserved (t, pi, function and SymPy names)"
    )


def test_reserved_table_quantity_and_index_names(tmp_path):
    msg = _error(_variant(tmp_path, 'name = "contact"\nkind', 'name = "t"\nkind'))
    assert msg.startswith("bad_wheelset.toml: table #1 (t), field 'name': 't' is reserved")
    msg = _error(_variant(tmp_path, 'name = "G"', 'name = "pi"'))
    assert msg.startswith("bad_wheelset.toml: quantity #1 (pi), field 'name': 'pi' is reserved")
    msg = _error(_variant(tmp_path, "over = { side", "over = { t = [1, 2], side"))
    assert msg.startswith("bad_wheelset.toml: element #1 (F_x{side}), field 'over': index variable 't' hides")


def test_e_stays_a_parameter_name():
    spec = load_spec(PAPER)
    assert spec.parameters["E"].value == 0.2


def test_parameter_named_like_a_state(tmp_path):
    msg = _error(_variant(tmp_path, "W = {", "dy_w = { value = 1.0 }\nW = {"))
    assert msg == "bad_wheelset.toml: parameter 'dy_w': the name is also a state of body 'w'"


# -- 8. expression limits, each with its own message -------------------------------------------


@pytest.mark.parametrize(
    "expression, expected",
    [
        ("(K_y^10000)^10000", "exponent 10000 is too large (limit 64 for a power of a variable) at column 5"),
        ("(K_y^64)^64", "power 'K_y**4096' has exponent 4096 (limit 64) at column 9"),
        ("1e999999999*K_y", "number '1e999999999' is too large for a double at column 1"),
        ("*".join(["K_y"] * 200_001), "expression is longer than 10000 characters (800003)"),
        ("+".join(["1"] * 2600) + "*K_y", "expression has more than 5000 tokens at column 5001"),
        ("(" * 100 + "K_y" + ")" * 100, "expression is nested more than 64 levels deep at column 65"),
        ("K_y*exp(1000)", "value 'exp(1000)' is not a finite real number at column 5"),
        ("K_y + 2^2000", "number '1148130695274254524232833201177681984'... is too large for a double at column 8"),
    ],
)
def test_expression_limits(tmp_path, expression, expected):
    msg = _error(_variant(tmp_path, 'stiffness = "K_y"', f'stiffness = "{expression}"'))
    assert msg.startswith("bad_wheelset.toml: element 'F_yL', field 'stiffness': " + expected), msg


def test_expression_limits_in_loads(tmp_path):
    old = 'moment = { z = "-I_wy*dphi_w*(dbeta_w - V/r_0)" }'
    msg = _error(_variant(tmp_path, old, 'moment = { z = "(dphi_w^10000)^10000" }'), derived=True)
    assert msg.startswith("bad_wheelset.toml: element 'gyro', field 'moment.z': exponent 10000 is too large"), msg
    msg = _error(_variant(tmp_path, old, 'moment = { z = "' + "(" * 70 + "1" + ")" * 70 + '" }'))
    assert msg.startswith("bad_wheelset.toml: element 'gyro', field 'moment.z': expression is nested more"), msg


def test_family_size_is_limited(tmp_path):
    groups = ", ".join(f"{{ v{k} = [1, 2] }}" for k in range(10))
    old = 'over = { side = ["L", "R"], pm = [1, -1] }\nfrom = { body = "ground"'
    new = f'over = [{{ side = ["L", "R"], pm = [1, -1] }}, {groups}]\nfrom = {{ body = "ground"'
    msg = _error(_variant(tmp_path, old, new))
    assert msg == "bad_wheelset.toml: element #2 (F_y{side}), field 'over': the family has more than 1000 members"


# -- 9. unused parameters and tables warn --------------------------------------------------------


def test_shipped_specs_give_no_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_spec(PAPER)
        load_spec(SMALL)


def test_unused_parameter_and_table_warn_in_one_line(tmp_path):
    path = _variant(tmp_path, "W = {", 'U = { value = 1.0, unit = "m" }\nW = {')
    with pytest.warns(SpecWarning) as record:
        load_spec(path)
    messages = [str(w.message) for w in record]
    assert messages == [
        "bad_wheelset.toml: parameter 'U' is not used by any expression or element "
        "(declare it runtime = true if only the Python layer reads it, record = true if nothing does)"
    ]
    recorded = _variant(tmp_path, "W = {", 'U = { value = 1.0, unit = "m", record = true }\nW = {')
    with warnings.catch_warnings():
        warnings.simplefilter("error", SpecWarning)
        assert load_spec(recorded).parameters["U"].record  # declared for the record: no warning
    path = _variant(
        tmp_path, "[[quantity]]", '[[table]]\nname = "spare"\nkind = "pwl"\nx = [0, 1]\ny = [0, 1]\n\n[[quantity]]'
    )
    with pytest.warns(SpecWarning, match=r"^bad_wheelset.toml: table 'spare' is not used by any element$"):
        load_spec(path)


def test_runtime_parameter_does_not_warn(tmp_path):
    path = _variant(tmp_path, "W = {", 'U = { value = 1.0, unit = "m", runtime = true }\nW = {')
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert load_spec(path).parameters["U"].runtime


# -- what the derivation would multiply out or differentiate stays small ---------------------


@pytest.mark.parametrize(
    "old, new, expected",
    [
        (
            'to = { body = "w", at = ["0", "-pm*d_w", "0"], bearing = true }',
            'to = { body = "w", at = ["(d_w + W + K_x + K_y + V + mu)^24", "0", "0"], bearing = true }',
            "element 'F_yL', field 'to.at[0]': expands to more than 100 terms (lever arms, masses and gravity",
        ),
        ('mass = "M_w"', 'mass = "(M_w + I_wx + I_wy + I_wz)^12"', "body 'w', field 'mass': expands to more than 100"),
        ('[gravity]\ng = "g"', '[gravity]\ng = "(g + W + V + mu)^8"', "[gravity], field 'g': expands to more than 100"),
        ('M_w"\ninertia', '(M_w + I_wx)^9"\ninertia', "body 'w', field 'mass' (times [gravity] g): expands to more"),
    ],
)
def test_expressions_the_derivation_expands_are_bounded(tmp_path, old, new, expected):
    path = _variant(tmp_path, old, new)
    if "(M_w + I_wx)^9" in new:
        path.write_text(path.read_text().replace('[gravity]\ng = "g"', '[gravity]\ng = "(g + W)^10"'))
    msg = _error(path)
    assert msg.startswith("bad_wheelset.toml: " + expected), msg


def test_load_too_large_to_differentiate(tmp_path):
    product = "*".join(f"sin({k}*y_w)" for k in range(1, 400))
    old = 'moment = { z = "-I_wy*dphi_w*(dbeta_w - V/r_0)" }'
    msg = _error(_variant(tmp_path, old, f'moment = {{ z = "{product}" }}'), derived=True)
    assert msg.startswith("bad_wheelset.toml: element 'gyro', field 'moment.z': expression is too large to differ")


def test_number_of_items_is_limited(tmp_path):
    sides = ", ".join(f'"S{k}"' for k in range(1000))
    pms = ", ".join(["1"] * 1000)
    old = 'over = { side = ["L", "R"], pm = [1, -1] }\nfrom = { body = "w"'
    text = SMALL.read_text()
    assert text.count(old) == 2
    path = tmp_path / "many.toml"
    path.write_text(text.replace(old, f'over = {{ side = [{sides}], pm = [{pms}] }}\nfrom = {{ body = "w"'))
    msg = _error(path)
    assert msg.startswith("many.toml: element #3 (F_z{side}), field 'over': ")
    assert msg.endswith("the spec has more than 2000 bodies, quantities and elements")
