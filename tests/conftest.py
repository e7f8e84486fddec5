"""Shared fixtures: the compiled vehicle, reference data, a private build cache; the Hypothesis profile."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

# The property tests draw the same examples on every run and machine (derandomize): a failure found once is
# found again by the next run, and no example database is written into the checkout.
settings.register_profile("railsim", derandomize=True, database=None, print_blob=True)
settings.load_profile("railsim")

REPO = Path(__file__).resolve().parents[1]
REFERENCE = REPO.parent / "shared" / "reference"
SPECS = REPO / "modelgen" / "vehicles"


@pytest.fixture(scope="session")
def reference_dir() -> Path:
    if not REFERENCE.is_dir():
        pytest.skip(f"reference data not found at {REFERENCE}")
    return REFERENCE


@pytest.fixture(scope="session")
def build_cache(tmp_path_factory) -> Path:
    """A private compiled-model cache for the whole test session."""
    d = tmp_path_factory.mktemp("railsim_cache")
    old = os.environ.get("RAILSIM_CACHE")
    os.environ["RAILSIM_CACHE"] = str(d)
    yield d
    if old is None:
        os.environ.pop("RAILSIM_CACHE", None)
    else:
        os.environ["RAILSIM_CACHE"] = old


@pytest.fixture()
def vehicle():
    """A fresh vehicle (aero none) with the default conical contact."""
    import railsim

    return railsim.load_vehicle(aero="none")


def hand_roles(*states: tuple[str, str, str, str, str], bodies: tuple[tuple[str, str], ...] = ()):
    """State roles declared by hand for a result built in a test: ``(name, kind, body, dof, unit)`` per state
    (kind ``position``, ``velocity``, ``internal`` or ``state``) and ``(body, role)`` per body."""
    from railsim.model.state_roles import StateRoles

    info = [{"name": n, "kind": k, "body": b, "dof": d, "unit": u, "spin": False} for n, k, b, d, u in states]
    return StateRoles.declared(info, [{"name": b, "role": r, "bogie": None} for b, r in bodies])


def moving(name: str, body: str, dof: str, unit: str) -> tuple[tuple[str, str, str, str, str], ...]:
    """The position ``name`` of ``body`` and its velocity ``d<name>``: two entries of :func:`hand_roles`."""
    return ((name, "position", body, dof, unit), ("d" + name, "velocity", body, dof, unit + "/s"))
