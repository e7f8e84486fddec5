"""Attractor classification (railsim.stability.attractors) on systems with known answers.

- Stuart–Landau z' = (mu + i w) z - |z|^2 z: a stable cycle |z| = sqrt(mu) at
  w / 2 pi Hz (periodic); two of them with incommensurate frequencies 2 and
  pi rad/s a 2-torus (quasi-periodic, largest Lyapunov exponent 0); with
  frequencies 2 and 4 a resonant torus, periodic on the section;
- Rössler (a = b = 0.2): c = 2.5 a period-1 cycle, c = 3.5 period 2 (the
  first period doubling), c = 5.7 chaotic;
- Lorenz-63 (sigma 10, rho 28, beta 8/3): chaotic, largest exponent 0.906 1/s;
- a lightly damped oscillator (zeta = 0.02): a decaying focus (equilibrium);
- x' = x^2 blows up: diverged.
"""

from __future__ import annotations

import numpy as np
import pytest

import modelgen
from railsim.stability.attractors import ATTRACTOR_KINDS, attractor_of


def _osc(i):
    r2 = f"(a{i}^2 + b{i}^2)"
    return [f"mu{i}*a{i} - w{i}*b{i} - {r2}*a{i}", f"w{i}*a{i} + mu{i}*b{i} - {r2}*b{i}"]


@pytest.fixture(scope="module")
def stuart_landau(build_cache):
    return modelgen.build_ode(
        "lyap_stuart_landau", ["a1", "b1", "a2", "b2"], _osc(1) + _osc(2),
        {"mu1": 1.0, "w1": 2.0, "mu2": 0.5, "w2": np.pi},
    )


@pytest.fixture(scope="module")
def rossler(build_cache):
    return modelgen.build_ode("attr_rossler", ["x", "y", "z"], ["-y - z", "x + a*y", "b + z*(x - c)"],
                              {"a": 0.2, "b": 0.2, "c": 5.7})


@pytest.fixture(scope="module")
def lorenz(build_cache):
    return modelgen.build_ode("lyap_lorenz", ["x", "y", "z"], ["sigma*(y - x)", "x*(rho - z) - y", "x*y - beta*z"],
                              {"sigma": 10.0, "rho": 28.0, "beta": 8 / 3})


@pytest.fixture(scope="module")
def oscillator(build_cache):
    return modelgen.build_ode("attr_damped", ["x", "v"], ["v", "-w^2*x - 2*zeta*w*v"], {"w": 6.0, "zeta": 0.02})


@pytest.fixture(scope="module")
def blowup(build_cache):
    return modelgen.build_ode("ens_blowup", ["x"], ["x^2"], {})


def test_a_stable_cycle_is_periodic_with_its_size_and_frequency(stuart_landau):
    a = attractor_of(stuart_landau, [0.3, 0.0, 0.0, 0.0], section="a1", record=40.0, settle=20.0,
                     size_states=("a1", "b1"), params={"mu2": -1.0})
    assert a.kind == "periodic" and a.multiplicity == 1
    assert a.size == pytest.approx(1.0, rel=1e-6)  # |z| = sqrt(mu1)
    assert a.frequency == pytest.approx(2.0 / (2 * np.pi), rel=1e-9)
    assert a.hunting


def test_a_cycle_reached_from_outside_is_undecided_until_it_settles(stuart_landau):
    # mu = 0.05: from |z| = 0.6 the size decays towards sqrt(0.05) = 0.224 with a decay that slows down
    # (rate 2 mu = 0.1 1/s near the cycle): not an equilibrium, though every early record shrinks
    from railsim.running.ensemble import Watch, integrate_ensemble
    from railsim.stability.attractors import classify

    params = {"mu1": 0.05, "mu2": -1.0}
    watch = Watch(watch=tuple(stuart_landau.state_names), section="a1")
    r = integrate_ensemble(stuart_landau, [[0.6, 0.0, 0.0, 0.0]], params=[params], t_end=20.0, dt=1e-3, watch=watch)
    first = classify(r, 0, size_states=("a1", "b1"))
    assert first.kind == "undecided" and first.trend < -0.1
    a = attractor_of(stuart_landau, [0.6, 0.0, 0.0, 0.0], section="a1", record=20.0, size_states=("a1", "b1"),
                     params=params, looks=20)
    assert a.kind == "periodic" and a.size == pytest.approx(np.sqrt(0.05), rel=1e-3)


def test_two_incommensurate_oscillators_are_a_torus(stuart_landau):
    a = attractor_of(stuart_landau, [1.0, 0.0, 0.7, 0.0], section="a1", record=200.0, settle=20.0,
                     size_states=("a1", "b1"), lyapunov=True)
    assert a.kind == "quasi-periodic" and a.multiplicity == 0
    assert abs(a.lyapunov) < 0.05  # the largest exponent of a torus is zero


def test_a_resonant_torus_is_periodic_on_the_section(stuart_landau):
    a = attractor_of(stuart_landau, [1.0, 0.0, 0.7, 0.0], section="a1", record=100.0, settle=20.0,
                     size_states=("a1", "b1"), params={"w2": 4.0})
    assert a.kind == "periodic" and a.multiplicity == 1


@pytest.mark.parametrize("c, kind, multiplicity", [(2.5, "periodic", 1), (3.5, "periodic", 2), (5.7, "chaotic", 0)])
def test_the_rossler_period_doubling_route(rossler, c, kind, multiplicity):
    a = attractor_of(rossler, [1.0, 1.0, 0.0], section="y", record=400.0, settle=200.0, params={"c": c},
                     size_states=("x", "y"), dt=2e-3, lyapunov=True)
    assert a.kind == kind and a.multiplicity == multiplicity
    if kind == "chaotic":
        assert a.lyapunov == pytest.approx(0.071, abs=0.03)  # Rössler's largest exponent at c = 5.7


def test_lorenz_is_chaotic_by_the_samples_and_by_its_exponent(lorenz):
    a = attractor_of(lorenz, [1.0, 1.0, 20.0], section="z", section_value=27.0, record=100.0, settle=20.0,
                     size_states=("x",), lyapunov=True)
    assert a.kind == "chaotic"
    assert a.divergence > 0.3
    assert a.lyapunov == pytest.approx(0.906, abs=0.15)


def test_a_decaying_focus_is_the_equilibrium(oscillator):
    # decay rate zeta w = 0.12 1/s: from 1 to 1e-5 (the equilibrium size) takes 96 s; over records of 5 s
    # it decays at an undiminished rate and is the equilibrium once below the hunting size
    a = attractor_of(oscillator, [1.0, 0.0], section="x", record=5.0, looks=40, size_states=("x",),
                     hunting_size=0.1)
    assert a.kind == "equilibrium" and not a.hunting
    assert a.size < 0.1
    b = attractor_of(oscillator, [1.0, 0.0], section="x", record=5.0, looks=40, size_states=("x",),
                     hunting_size=1e-3, equilibrium_size=1e-12)
    assert b.kind == "equilibrium" and b.size < 1e-3


def test_a_cycle_at_the_flange_is_flange_bounded(stuart_landau):
    a = attractor_of(stuart_landau, [0.3, 0.0, 0.0, 0.0], section="a1", record=40.0, settle=20.0,
                     size_states=("a1", "b1"), params={"mu2": -1.0}, flange_clearance=0.9)
    assert a.kind == "flange-bounded" and a.motion == "periodic" and a.hunting


def test_a_blow_up_is_diverged(blowup):
    a = attractor_of(blowup, [1.0], section="x", record=2.0, dt=1e-4)
    assert a.kind == "diverged" and not a.hunting
    assert a.kind in ATTRACTOR_KINDS
