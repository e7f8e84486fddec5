"""Wheel and rail profiles under their former name: re-exports, kept so that existing imports work.

In: nothing of its own.
Out: the public names of the three profile modules, so that
``from railsim.contact.profiles import s1002, load_profile, ...`` keeps
working for existing code and users:

- :mod:`railsim.contact.profile`: the profile classes (:class:`WheelProfile`,
  :class:`RailProfile`, :class:`ProfileError`, their validation and
  interpolation), :func:`cant` and :func:`head_inclination`;
- :mod:`railsim.contact.standard_profiles`: :func:`s1002`, :func:`rail_60e1`
  / :func:`uic60` and :func:`conical`;
- :mod:`railsim.contact.profile_io`: the file readers :func:`read_yz` and
  :func:`read_simpack`, their checks and :func:`load_profile` (profiles by
  command-line name or path).

New code imports from those modules directly; nothing is defined here.
"""

from railsim.contact.profile import (
    HEAD_DEPTHS,
    MAX_COORDINATE,
    MAX_INCLINATION,
    MAX_PROFILE_POINTS,
    MIN_PROFILE_POINTS,
    ArrayLike,
    Kind,
    ProfileError,
    RailProfile,
    WheelProfile,
    cant,
    head_inclination,
)
from railsim.contact.profile_io import (
    MAX_FILE_BYTES,
    MAX_HEIGHT_EXTENT,
    MAX_LATERAL_EXTENT,
    MIN_LATERAL_EXTENT,
    PROFILE_SUFFIXES,
    RAIL_NAMES,
    WHEEL_NAMES,
    inclination_from_text,
    load_profile,
    read_simpack,
    read_yz,
)
from railsim.contact.standard_profiles import (
    S1002_FLANGE_BACK,
    S1002_SECTIONS,
    S1002Section,
    conical,
    rail_60e1,
    s1002,
    s1002_radius_increment_mm,
    uic60,
)

#: The former private name of :data:`railsim.contact.profile_io.PROFILE_SUFFIXES` (railsim.model.vehicle uses it).
_PROFILE_SUFFIXES = PROFILE_SUFFIXES

__all__ = [
    "ProfileError",
    "WheelProfile",
    "RailProfile",
    "S1002Section",
    "S1002_SECTIONS",
    "S1002_FLANGE_BACK",
    "s1002_radius_increment_mm",
    "s1002",
    "conical",
    "rail_60e1",
    "uic60",
    "cant",
    "head_inclination",
    "HEAD_DEPTHS",
    "read_yz",
    "read_simpack",
    "load_profile",
    "WHEEL_NAMES",
    "RAIL_NAMES",
    # importable from here before the split too
    "ArrayLike",
    "Kind",
    "MAX_COORDINATE",
    "MAX_FILE_BYTES",
    "MAX_HEIGHT_EXTENT",
    "MAX_LATERAL_EXTENT",
    "MAX_PROFILE_POINTS",
    "MIN_LATERAL_EXTENT",
    # new with the split
    "MAX_INCLINATION",
    "MIN_PROFILE_POINTS",
    "PROFILE_SUFFIXES",
    "inclination_from_text",
]
