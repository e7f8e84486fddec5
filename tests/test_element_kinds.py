"""The element kinds beyond the paper's: a rotational spring–damper (anti-roll bar) and a six-component bushing.

Each is derived in a small spec and its equations compared with the ones
written down by hand from the element's definition (small-angle kinematics,
+F on ``from``, -F on ``to``, deflection u_to - u_from); the compiled model
gives the same accelerations and its output channels the same forces.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from modelgen.derive import derive
from modelgen.elements import ELEMENT_KINDS, ElementKind
from modelgen.spec import SpecError, load_spec

pytestmark = pytest.mark.filterwarnings("ignore:.*is not used by any expression")  # one parameter set for all specs

HEADER = """
[model]
name = "{name}"

[parameters]
M = {{ value = 500.0, unit = "kg", description = "mass" }}
I_x = {{ value = 80.0, unit = "kg m^2", description = "roll inertia" }}
I_c = {{ value = 200.0, unit = "kg m^2", description = "roll inertia of the second body" }}
K_y = {{ value = 2.0e5, unit = "N/m", description = "lateral stiffness" }}
C_y = {{ value = 3.0e3, unit = "N s/m", description = "lateral damping" }}
K_r = {{ value = 4.0e4, unit = "N m/rad", description = "roll stiffness" }}
C_r = {{ value = 1.0e3, unit = "N m s/rad", description = "roll damping" }}
h = {{ value = 0.3, unit = "m", description = "height of the bushing under the centre of mass" }}

[[body]]
name = "ground"
mass = 0

[[body]]
name = "f"
role = "frame"
mass = "M"
inertia = {{ x = "I_x", y = "I_x", z = "I_x" }}
dofs = ["y", "phi"]

[[body]]
name = "c"
role = "car_body"
mass = "M"
inertia = {{ x = "I_c", y = "I_c", z = "I_c" }}
dofs = ["phi"]
"""

BUSHING = """
[[element]]
kind = "bushing"
name = "B"
label = "bushing"
from = { body = "f", at = ["0", "0", "h"] }
to = { body = "ground", at = ["0", "0", "h"] }
stiffness = { y = "K_y", phi = "K_r" }
damping = { y = "C_y", phi = "C_r" }
"""

ANTI_ROLL_BAR = """
[[element]]
kind = "rotational_spring_damper"
name = "M_arb"
label = "anti-roll bar"
from = "f"
to = "c"
axis = "x"
stiffness = "K_r"
damping = "C_r"
"""


def _spec(tmp_path, name: str, *elements: str):
    path = tmp_path / f"{name}.toml"
    path.write_text(HEADER.format(name=name) + "".join(elements))
    return load_spec(path)


def _accelerations(system, values: dict[str, float]) -> dict[str, float]:
    """The system's right-hand side at ``values`` (states and parameters), intermediates substituted."""
    subs = {sp.Symbol(k, real=True): v for k, v in values.items()}
    for w, e in system.intermediates:
        subs[w] = float(e.subs(subs))
    return {s.name: float(f.subs(subs)) for s, f in zip(system.states, system.rhs)}


PARAMS = {"M": 500.0, "I_x": 80.0, "I_c": 200.0, "K_y": 2.0e5, "C_y": 3.0e3, "K_r": 4.0e4, "C_r": 1.0e3, "h": 0.3}


def test_a_bushing_gives_the_forces_and_moments_of_its_definition(tmp_path):
    spec = _spec(tmp_path, "bushing", BUSHING)
    d = derive(spec)
    system = d.system()
    state = {"y_f": 2e-3, "phi_f": -1e-3, "phi_c": 0.0, "dy_f": 0.01, "dphi_f": 0.02, "dphi_c": 0.0}
    rhs = _accelerations(system, {**PARAMS, **state})
    p = PARAMS
    # the point at (0, 0, h) moves y - h phi laterally; the bushing pulls it back to the ground's point
    delta, rate = -(state["y_f"] - p["h"] * state["phi_f"]), -(state["dy_f"] - p["h"] * state["dphi_f"])
    F_y = p["K_y"] * delta + p["C_y"] * rate  # on f (from)
    M_x = p["K_r"] * -state["phi_f"] + p["C_r"] * -state["dphi_f"]
    roll = (-p["h"] * F_y + M_x) / p["I_x"]  # the force's moment about the centre of mass: arm (0, 0, h) x F
    assert rhs["dy_f"] == pytest.approx(F_y / p["M"], rel=1e-12)
    assert rhs["dphi_f"] == pytest.approx(roll, rel=1e-12)
    assert rhs["dphi_c"] == 0.0
    channels = {c.name: c for c in system.outputs}
    assert {"B_Fy", "B_Mx"} <= set(channels) and channels["B_Mx"].quantity == "element moment"
    assert channels["B_Fy"].unit == "N" and channels["B_Mx"].unit == "N m"


def test_an_anti_roll_bar_couples_the_roll_of_two_bodies_and_nothing_else(tmp_path):
    spec = _spec(tmp_path, "arb", ANTI_ROLL_BAR)
    system = derive(spec).system()
    state = {"y_f": 5e-3, "phi_f": 2e-3, "phi_c": -1e-3, "dy_f": 0.1, "dphi_f": 0.0, "dphi_c": 0.05}
    rhs = _accelerations(system, {**PARAMS, **state})
    p = PARAMS
    M = p["K_r"] * (state["phi_c"] - state["phi_f"]) + p["C_r"] * (state["dphi_c"] - state["dphi_f"])
    assert rhs["dphi_f"] == pytest.approx(M / p["I_x"], rel=1e-12)  # +M on from
    assert rhs["dphi_c"] == pytest.approx(-M / p["I_c"], rel=1e-12)  # -M on to: the bar's moments cancel
    assert rhs["dy_f"] == 0.0  # no force, no lateral motion


def test_the_compiled_anti_roll_bar_matches_its_derivation(tmp_path):
    from modelgen.generated import compile_spec
    from modelgen.model import CompiledODE

    spec_path = tmp_path / "arb_compiled.toml"
    spec_path.write_text(HEADER.format(name="arb_compiled") + ANTI_ROLL_BAR)
    model = CompiledODE(compile_spec(spec_path), PARAMS)
    x = np.zeros(model.n_states)
    x[model.state_index("phi_f")], x[model.state_index("dphi_c")] = 2e-3, 0.05
    M = PARAMS["K_r"] * (0.0 - 2e-3) + PARAMS["C_r"] * 0.05
    dx = model.rhs(0.0, x)
    assert dx[model.state_index("dphi_c")] == pytest.approx(-M / PARAMS["I_c"], rel=1e-12)
    assert model.outputs(0.0, x)["M_arb"] == pytest.approx(M, rel=1e-12)
    J = model.jacobian(0.0, x)
    assert J[model.state_index("dphi_f"), model.state_index("phi_c")] == pytest.approx(PARAMS["K_r"] / PARAMS["I_x"])


@pytest.mark.parametrize(
    "old, new, expected",
    [
        ('to = "c"', 'to = "f"', "element 'M_arb', field 'to': the element joins body 'f' to itself"),
        ('axis = "x"', 'axis = "roll"', "element 'M_arb', field 'axis': unknown axis 'roll'"),
        ('stiffness = "K_r"', 'stiffness = "-K_r"', "element 'M_arb', field 'stiffness': must be >= 0"),
        ('from = "f"', 'from = "q"', "element 'M_arb', field 'from': unknown body 'q'"),
    ],
)
def test_bad_anti_roll_bars_fail_in_one_line(tmp_path, old, new, expected):
    path = tmp_path / "bad.toml"
    path.write_text(HEADER.format(name="bad") + ANTI_ROLL_BAR.replace(old, new))
    with pytest.raises(SpecError) as err:
        load_spec(path)
    assert str(err.value).startswith(f"bad.toml: {expected}"), str(err.value)


@pytest.mark.parametrize(
    "old, new, expected",
    [
        ("stiffness = { y = ", "stiffness = { roll = 1, y = ", "field 'stiffness': unknown component 'roll'"),
        ('damping = { y = "C_y", phi = "C_r" }', 'damping = "C_y"', "field 'damping': must be a table of x, y"),
        (
            'stiffness = { y = "K_y", phi = "K_r" }\ndamping = { y = "C_y", phi = "C_r" }',
            "",
            "a bushing needs at least one stiffness or damping component",
        ),
    ],
)
def test_bad_bushings_fail_in_one_line(tmp_path, old, new, expected):
    path = tmp_path / "bad.toml"
    assert old in BUSHING
    path.write_text(HEADER.format(name="bad") + BUSHING.replace(old, new))
    with pytest.raises(SpecError) as err:
        load_spec(path)
    assert str(err.value).startswith("bad.toml: element 'B'") and expected in str(err.value), str(err.value)


def test_every_kind_is_one_class_that_says_its_fields_and_quantities():
    assert set(ELEMENT_KINDS) == {
        "spring_damper",
        "series_damper",
        "pwl_spring",
        "rotational_spring_damper",
        "bushing",
        "wheel_rail_contact",
        "load",
    }
    for name, kind in ELEMENT_KINDS.items():
        assert isinstance(kind, ElementKind) and kind.kind == name and kind.fields
        assert type(kind).read is not ElementKind.read  # each reads its own fields
