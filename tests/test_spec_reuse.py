"""One compile per spec: a spec whose numbers alone changed reuses the compiled module."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import railsim
from modelgen.generated import DEFAULT_SPEC, runtime_values, structure_key
from railsim.errors import InputError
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
    spec = _edited(tmp_path, "neg.toml", K_PX, "K_px = { value = -1.0")
    with pytest.raises(InputError, match=r"neg\.toml: parameter K_px=-1 \[N/m\]: must not be negative"):
        railsim.load_vehicle(spec=spec)


def test_contact_defaults_are_the_paper_vehicles():
    """The contact functions' defaults (railsim.contact.defaults) are paper.toml's r_0, N_0, E_mod and nu."""
    from railsim.contact import defaults

    values = {p["name"]: p["value"] for p in runtime_values(DEFAULT_SPEC)["parameters"]}
    assert (defaults.NOMINAL_RADIUS, defaults.NORMAL_LOAD) == (values["r_0"], values["N_0"])
    assert (defaults.YOUNG_MODULUS, defaults.POISSON) == (values["E_mod"], values["nu"])
    weight = values["g"] * (values["M_c"] + 2 * values["M_f"] + 4 * values["M_w"])
    assert defaults.NORMAL_LOAD == pytest.approx(weight / 8, rel=1e-12)
