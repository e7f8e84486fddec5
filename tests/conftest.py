"""Shared fixtures: the compiled vehicle, reference data, a private build cache."""

from __future__ import annotations

from pathlib import Path

import pytest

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
    import os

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
