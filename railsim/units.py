"""Speeds between SI and the railway's km/h: the one place the factor 3.6 lives.

SI (m/s) is used everywhere inside railsim; km/h only at the command line,
in figures, in JSON fields named ``*_kmh`` and in messages.
"""

from __future__ import annotations

#: Metres per second in one km/h.
KMH = 1.0 / 3.6


def kmh(speed: float) -> float:
    """``speed`` [m/s] in km/h."""
    return 3.6 * speed


def from_kmh(speed_kmh: float) -> float:
    """``speed_kmh`` [km/h] in m/s."""
    return speed_kmh / 3.6


def kmh_or_none(speed: float | None) -> float | None:
    """``speed`` [m/s] in km/h; None for an undefined speed (None or NaN), as strict JSON writes it."""
    return None if speed is None or speed != speed else kmh(float(speed))
