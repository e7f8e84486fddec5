"""The contact's creepages, wear number and power as output channels: what a wheel-maintenance study reads."""

from __future__ import annotations

import numpy as np
import pytest

import railsim
from railsim.track.synthetic import synthetic_track


@pytest.fixture(scope="module")
def run():
    model = railsim.load_vehicle(aero="steady").with_params(V=200 / 3.6)
    model = model.with_track(synthetic_track("german-low", 150.0, seed=2))
    result = railsim.simulate(model, t_end=1.0)
    return model, result.outputs(model)


def test_the_wear_number_is_the_creep_forces_times_the_creepages(run):
    _, out = run
    for w in range(1, 5):
        for side in "LR":
            k = f"{side}{w}"
            tx, ty, msp = (out[f"{q}_{k}"].values for q in ("Tx", "Ty", "Msp"))
            nux, nuy, nusp = (out[f"{q}_{k}"].values for q in ("nux", "nuy", "nusp"))
            tgamma = out[f"Tgamma_{k}"].values
            # assembled here from the other channels: T gamma = -(Tx nux + Ty nuy + Msp nusp)
            np.testing.assert_allclose(tgamma, -(tx * nux + ty * nuy + msp * nusp), rtol=1e-9, atol=1e-9)
            # the creep forces oppose the creepages: the contact only dissipates
            assert tgamma.min() >= -1e-9 * max(1.0, tgamma.max()), k
            assert out[f"Tgamma_{k}"].attrs["units"] == "N" and out[f"nusp_{k}"].attrs["units"] == "1/m"


def test_the_contact_power_is_the_speed_times_the_wear_number(run):
    model, out = run
    v = model.params["V"]
    np.testing.assert_allclose(out["Pc_L1"].values, v * out["Tgamma_L1"].values, rtol=1e-12)
    # on irregular track at 200 km/h the leading wheels dissipate a few watts to a few hundred
    energy = np.trapezoid(out["Pc_L1"].values, out["time"].values)
    assert 0.1 < energy < 1e4  # J over the second


def test_the_creep_force_is_kalkers_coefficient_times_the_creepage(run):
    # Tx = -eps f11 nux with f11 = G a b C11 (N/N_0)^(2/3) from the wheelset's table at its y, eps <= 1 the
    # saturation: the ratio -Tx/nux is f11 below saturation and never above it
    model, out = run
    t = model.contact_tables["w1"]
    # the table is read at the wheelset's displacement relative to the track under it
    y = railsim.simulate(model, t_end=1.0).dof("y_w1") - out["y_t1"].values
    g = model.params["E_mod"] / (2 * (1 + model.params["nu"]))
    abc11 = np.interp(y, t.y, t.channels["a_R"] * t.channels["b_R"] * t.channels["C11_R"])
    f11 = g * abc11 * (out["N_R1"].values / model.params["N_0"]) ** (2 / 3)
    tx, nux = out["Tx_R1"].values, out["nux_R1"].values
    jumps = np.array([-0.21e-3, 0.21e-3])  # S1002/60E1's contact jumps near the centre: a b C11 steps there
    smooth = np.min(np.abs(y[:, None] - jumps[None, :]), axis=1) > 0.1e-3
    big = (np.abs(nux) > 0.3 * np.abs(nux).max()) & smooth
    ratio = -tx[big] / nux[big] / f11[big]
    # Shen-Hedrick-Elkins: eps = 1 - beta/3 + ... with beta = |F|/(mu N), some 0.3 here
    assert ratio.max() < 1 + 1e-3 and 0.8 < np.median(ratio) < 1.0
