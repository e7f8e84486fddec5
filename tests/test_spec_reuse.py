"""One compile per spec: a spec whose numbers alone changed reuses the compiled module."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import railsim
from modelgen.generated import DEFAULT_SPEC, runtime_values, structure_key
from railsim.model.vehicle import vehicle_library
from railsim.stability.equilibrium import equilibrium


def _edited(tmp_path: Path, name: str, old: str, new: str) -> Path:
    text = DEFAULT_SPEC.read_text()
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new, 1))
    return path


K_PX = "K_px = { value = 1.068e7"


def test_numbers_do_not_enter_the_key_but_structure_does(tmp_path):
    base = structure_key(DEFAULT_SPEC)
    assert structure_key(_edited(tmp_path, "a.toml", K_PX, "K_px = { value = 2.0e7")) == base
    assert structure_key(_edited(tmp_path, "b.toml", "y = [0.0, 0.0, 9000.0, 43500.0]", "y = [0.0, 0.0, 1.0, 2.0]"))
    assert structure_key(_edited(tmp_path, "c.toml", 'stiffness = "K_px"', 'stiffness = "2*K_px"')) != base
    assert (
        structure_key(_edited(tmp_path, "d.toml", 'dofs = ["y", "psi", "beta"]', 'dofs = ["y", "beta", "psi"]')) != base
    )


def test_an_edited_number_loads_the_same_module_with_the_new_value(tmp_path):
    a = _edited(tmp_path, "a.toml", K_PX, "K_px = { value = 2.0e7")
    b = _edited(tmp_path, "b.toml", K_PX, "K_px = { value = 3.0e7")
    library_a = vehicle_library(a)
    assert vehicle_library(b) is library_a  # no second compile
    # the library holds names, not numbers (those come from the spec at every load)
    assert library_a.metadata["parameters"][12] == "K_px" and "tables" in library_a.metadata
    assert all(set(t) == {"name", "kind", "slot"} for t in library_a.metadata["tables"])
    model = railsim.load_vehicle(aero="none", spec=b)
    assert model.params["K_px"] == 3.0e7 and model.parameter_info["K_px"]["value"] == 3.0e7
    assert runtime_values(b)["parameters"][12]["name"] == "K_px"
    x = np.zeros(model.n_states)
    x[model.state_index("psi_w1")] = 1e-3  # yaw of wheelset 1 stretches its longitudinal springs
    shipped = railsim.load_vehicle(aero="none")
    ratio = model.outputs(0.0, x)["F_xfL1"] / shipped.outputs(0.0, x)["F_xfL1"]
    assert ratio == pytest.approx(3.0e7 / 1.068e7, rel=1e-12)


def test_an_edited_characteristic_takes_effect(tmp_path):
    """The bump-stop clearance moved from 40 to 30 mm: the car body's equilibrium lean engages it earlier."""
    spec = _edited(
        tmp_path,
        "bump.toml",
        "x = [0.0, 0.04, 0.041, 0.045]",
        "x = [0.0, 0.03, 0.031, 0.045]",
    )
    model = railsim.load_vehicle(aero="steady", spec=spec, V=550 / 3.6)
    out = model.outputs(0.0, equilibrium(model))
    assert 0.030 < abs(out["F_yzd2_deflection"]) < 0.031 and out["F_yzd2_engaged"] == 1.0  # shipped: 40.42 mm
    assert model.metadata["tables"][2]["x"] == [0.0, 0.03, 0.031, 0.045]


def test_a_non_physical_number_is_one_line_naming_the_file(tmp_path):
    from modelgen.spec import SpecError

    spec = _edited(tmp_path, "neg.toml", K_PX, "K_px = { value = -1.0")
    with pytest.raises(SpecError, match=r"neg\.toml: element 'F_xfL1', field 'stiffness': must be >= 0"):
        railsim.load_vehicle(spec=spec)  # the spec reader's check, on every path (the structure is cached)


def test_contact_defaults_are_the_paper_vehicles():
    """The contact functions' defaults (railsim.contact.defaults) are paper.toml's r_0, N_0, E_mod and nu."""
    from railsim.contact import defaults

    values = {p["name"]: p["value"] for p in runtime_values(DEFAULT_SPEC)["parameters"]}
    assert (defaults.NOMINAL_RADIUS, defaults.NORMAL_LOAD) == (values["r_0"], values["N_0"])
    assert (defaults.YOUNG_MODULUS, defaults.POISSON) == (values["E_mod"], values["nu"])
    weight = values["g"] * (values["M_c"] + 2 * values["M_f"] + 4 * values["M_w"])
    assert defaults.NORMAL_LOAD == pytest.approx(weight / 8, rel=1e-12)


def test_every_spec_is_validated_whatever_the_cache_holds(tmp_path):
    """The structure of the paper's vehicle is compiled (installed); a copy with a negative stiffness, a NaN in
    a characteristic or a description of the wrong type has the same structure key and was accepted without a
    check (issue 22). Each is now refused with the one line of the spec reader; the valid copy still loads."""
    from modelgen.spec import SpecError

    cases = [
        (K_PX, "K_px = { value = -1.068e7", "field 'stiffness': must be >= 0"),
        ("x = [0.0, 0.04, 0.041, 0.045]", "x = [0.0, 0.04, nan, 0.045]", "bump_stop"),
        ('description = "Longitudinal stiffness of primary suspension"', "description = 42", "parameter 'K_px'"),
    ]
    for k, (old, new, expected) in enumerate(cases):
        path = _edited(tmp_path, f"bad{k}.toml", old, new)
        with pytest.raises(SpecError, match=expected) as err:
            railsim.load_vehicle(aero="none", spec=path)
        assert "\n" not in str(err.value)
    good = _edited(tmp_path, "good.toml", K_PX, "K_px = { value = 2.0e7")
    assert railsim.load_vehicle(aero="none", spec=good).params["K_px"] == 2.0e7


def test_a_validated_spec_loads_again_without_sympy(tmp_path, build_cache):
    """The verdict of a spec's bytes is kept in the cache: the second load in a fresh process imports no SymPy."""
    import subprocess
    import sys

    good = _edited(tmp_path, "again.toml", K_PX, "K_px = { value = 2.5e7")
    code = (
        "import sys, railsim\n"
        f"m = railsim.load_vehicle(aero='none', spec={str(good)!r})\n"
        "print(m.params['K_px'], 'sympy' in sys.modules)\n"
    )
    runs = [subprocess.run([sys.executable, "-c", code], capture_output=True, text=True) for _ in range(2)]
    assert all(r.returncode == 0 for r in runs), runs[0].stderr
    first, second = (r.stdout.split() for r in runs)
    assert first == ["25000000.0", "True"]  # checked by the spec reader (SymPy) the first time
    assert second == ["25000000.0", "False"]  # then recognised by its bytes
