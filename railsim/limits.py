"""Sizes checked before work starts: memory of outputs and sweeps, number of integration steps.

A run whose output would not fit in memory, or that would take years, is
refused at once with a message that says how to make it smaller, instead of
allocating terabytes or hanging.  The memory budget is 2 GiB, or
``$RAILSIM_MEMORY_BUDGET`` (bytes).
"""

from __future__ import annotations

import os

from railsim.errors import InputError

#: Default memory budget of one result or sweep [bytes].
DEFAULT_MEMORY_BUDGET = 2 * 1024**3
#: Most integration steps of one run (about a day of wall time at 1e-4 s steps).
MAX_STEPS = 10**10
#: Most points of a speed sweep or table.
MAX_POINTS = 100_000


def memory_budget() -> int:
    """The memory budget [bytes]: ``$RAILSIM_MEMORY_BUDGET`` or 2 GiB."""
    text = os.environ.get("RAILSIM_MEMORY_BUDGET")
    if not text:
        return DEFAULT_MEMORY_BUDGET
    try:
        value = int(float(text))
    except (ValueError, OverflowError):  # not a number, or inf / nan
        raise InputError(f"RAILSIM_MEMORY_BUDGET={text!r}: expected a finite number of bytes") from None
    if value <= 0:
        raise InputError(f"RAILSIM_MEMORY_BUDGET={text!r}: must be positive")
    return value


def _gib(n: float) -> str:
    return f"{n / 1024**3:.3g} GiB"


def check_memory(what: str, nbytes: float, advice: str) -> None:
    """Refuse ``what`` when it needs more than the memory budget.

    Parameters
    ----------
    what : str
        What would be allocated, e.g. ``"the output (1e9 rows x 62 states)"``.
    nbytes : float
        Its size [bytes].
    advice : str
        How to make it smaller, e.g. ``"raise --output-dt or shorten --t-end"``.
    """
    budget = memory_budget()
    if not nbytes <= budget:
        raise InputError(f"{what} would need {_gib(nbytes)}, over the {_gib(budget)} memory budget: {advice}")


def check_steps(n_steps: float, advice: str) -> None:
    """Refuse a run of more than :data:`MAX_STEPS` integration steps."""
    if not n_steps <= MAX_STEPS:
        raise InputError(f"{n_steps:.3g} integration steps are more than the limit of {MAX_STEPS:.0e}: {advice}")


def check_points(what: str, n_points: float, advice: str, limit: int = MAX_POINTS) -> None:
    """Refuse a sweep or table of more than ``limit`` points."""
    if not n_points <= limit:
        raise InputError(f"{what}: {n_points:.3g} points are more than the limit of {limit}: {advice}")


def output_bytes(n_rows: float, n_states: int) -> float:
    """Memory of a stored trajectory: the rows, their concatenation and the NetCDF/xarray copy [bytes]."""
    return 3.0 * 8.0 * n_rows * n_states
